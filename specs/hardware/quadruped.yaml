# The paper's robot (sec. 2.3.1): an L-card+ main board, two H8 sensor controllers behind one
# serial line, and the HSWB-01 servo board behind another. Port names are the board's; any
# pyserial URL works too (loop://, socket://host:port, spy:///dev/ttyS1).
name: quadruped on L-card+
period_ms: 200            # the control period; the spec's `period` is the default
watchdog_ms: 600          # no valid sensor frame for this long: send Stop
sensors:
  port: /dev/ttyS1
  baud: 38400
  frame: [dist, heading, ir]     # the order of the S frame's fields (docs/protocol.md)
motors:
  port: /dev/ttyS2
  baud: 38400
calibration:
  # Sharp GP2D02: an 8-bit count that falls as distance grows; cm = a / (count - b) - c
  dist: {a: 2034, b: 50, c: 4.5}
  # RDCM-802: 8 directions, 0..7 clockwise from north; degrees = raw * scale + offset
  heading: {scale: 45, offset: 0}
# yaml-language-server: $schema=../../pfc/schemas/hardware.schema.json
