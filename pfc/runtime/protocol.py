"""pfc's serial wire protocol, version 1 (docs/protocol.md): framing, CRC, a resynchronising reader.

Frames are one ASCII line, readable in a serial terminal:

    $<type>,<seq>[,<field>...]*<CRC>\r\n

`type` is one letter (S sensor frame, C command, A acknowledgement), `seq` a decimal
sequence number 0..65535, and CRC four upper-case hex digits of CRC-16/CCITT-FALSE
(polynomial 0x1021, initial value 0xFFFF) over every byte between `$` and `*`. A compiled
package carries this file unchanged; it needs only the standard library.
"""

from __future__ import annotations

VERSION = 1
MAX_FRAME = 160            # bytes from `$` to the line end; longer is noise
SEQ_MOD = 65536
TYPES = frozenset("SCA")   # a later version's new types are malformed to this one
_HEX = frozenset(b"0123456789ABCDEF")


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE, bit by bit: the same 10 lines a microcontroller runs."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def encode(kind: str, seq: int, fields=()) -> bytes:
    body = ",".join([kind, str(seq % SEQ_MOD), *map(str, fields)]).encode("ascii")
    return b"$" + body + b"*%04X\r\n" % crc16(body)


class Counters:
    __slots__ = ("frames", "bad_crc", "malformed", "duplicates", "noise_bytes")

    def __init__(self):
        self.frames = self.bad_crc = self.malformed = self.duplicates = self.noise_bytes = 0

    def as_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.__slots__}


class FrameReader:
    """Feed it bytes as they arrive; it yields (type, seq, fields) of every valid frame.

    Anything else is counted and skipped: bytes outside a frame, a frame whose CRC does
    not match, one cut short by a new `$` (interleaved or truncated), one too long, and
    a repeat of the sequence number just accepted for that frame type.
    """

    def __init__(self):
        self.buffer = bytearray()
        self.counters = Counters()
        self.last_seq: dict[str, int] = {}

    def feed(self, data: bytes):
        self.buffer += data
        out = []
        while True:
            start = self.buffer.find(b"$")
            if start < 0:
                self.counters.noise_bytes += len(self.buffer)
                self.buffer.clear()
                return out
            if start:
                self.counters.noise_bytes += start
                del self.buffer[:start]
            end = self.buffer.find(b"\n")
            again = self.buffer.find(b"$", 1)
            if again != -1 and (end == -1 or again < end):
                self.counters.malformed += 1          # cut short: a new frame began inside it
                del self.buffer[:again]
                continue
            if end == -1:
                if len(self.buffer) >= MAX_FRAME:         # no room left for the line end
                    self.counters.malformed += 1
                    self.buffer.clear()
                return out
            if end + 1 > MAX_FRAME:                   # too long, however it arrived
                self.counters.malformed += 1
                del self.buffer[:end + 1]
                continue
            line = bytes(self.buffer[1:end])
            if line.endswith(b"\r"):
                line = line[:-1]                      # one `\r` before the `\n`; any other is malformed
            del self.buffer[:end + 1]
            frame = self._parse(line)
            if frame is not None:
                out.append(frame)

    def _parse(self, line: bytes):
        body, star, crc = line.rpartition(b"*")
        if not star or len(crc) != 4 or not all(c in _HEX for c in crc) or b"*" in body:   # one `*`, 4 hex digits
            self.counters.malformed += 1
            return None
        try:
            expected = int(crc, 16)
            text = body.decode("ascii")
        except ValueError:
            self.counters.malformed += 1
            return None
        if crc16(body) != expected:
            self.counters.bad_crc += 1
            return None
        parts = text.split(",")
        if len(parts) < 2 or parts[0] not in TYPES or not 1 <= len(parts[1]) <= 5 or not parts[1].isdigit() \
                or int(parts[1]) >= SEQ_MOD or not all(" " <= c <= "~" for c in text):
            self.counters.malformed += 1              # as docs/protocol.md's frame layout says
            return None
        kind, seq = parts[0], int(parts[1])
        if self.last_seq.get(kind) == seq:
            self.counters.duplicates += 1
            return None
        self.last_seq[kind] = seq
        self.counters.frames += 1
        return kind, seq, parts[2:]


# ---------------------------------------------------------------- the frames pfc uses

def receiver_field(seen) -> str:
    """One receiver's field: `-` (nothing), `W<id>` (wide beam) or `S<id>` (narrow beam), or
    several of those joined by `+` when frames of several landmarks came through.
    `seen` is None, one (beam, id) pair, or a list of them."""
    if not seen:
        return "-"
    pairs = [seen] if isinstance(seen, tuple) else seen
    return "+".join(("W" if beam == "wide" else "S") + str(id_) for beam, id_ in pairs)


def sensor_fields(distances, heading, receivers) -> list[str]:
    """S frame fields: raw distance counts, the raw compass value, then each receiver's field."""
    return [*map(str, distances), str(heading), *map(receiver_field, receivers)]


def parse_receiver(field: str):
    """None, {"beam", "id"}, or a list of those (several landmarks): as the controller reads them."""
    if field == "-":
        return None
    out = []
    for part in field.split("+"):
        if len(part) >= 2 and part[0] in "WS" and part[1:].isdigit() and len(part) <= 11:
            out.append({"beam": "wide" if part[0] == "W" else "short", "id": int(part[1:])})
        else:
            raise ValueError(f"bad receiver field {field!r}")
    return out[0] if len(out) == 1 else out


def command_fields(command: str, left: int, right: int) -> list[str]:
    return [command, str(left), str(right)]
