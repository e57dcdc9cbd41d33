"""The wire protocol: CRC against independent implementations, the doc's examples, and a reader
that survives corruption, truncation, duplication and interleaving, over real serial ports."""

import binascii
import os
import random
import re
import shutil
import subprocess
from types import SimpleNamespace

import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st

from pfc.runtime.protocol import FrameReader, crc16, encode, parse_receiver, sensor_fields

from conftest import ROOT

DOC = (ROOT / "docs" / "protocol.md").read_text()
EXAMPLES = re.findall(r"^    (\$[A-Z],[^\n]+)$", DOC, re.M)


@given(st.binary(max_size=200))
def test_crc_matches_binascii(data):
    assert crc16(data) == binascii.crc_hqx(data, 0xFFFF)


def test_crc_check_value():
    assert crc16(b"123456789") == 0x29B1


def test_the_docs_worked_examples_verify():
    assert len(EXAMPLES) == 4
    for frame in EXAMPLES:
        body, crc = frame[1:].split("*")
        assert int(crc, 16) == crc16(body.encode())
        kind, seq, *fields = body.split(",")
        assert encode(kind, int(seq), fields) == (frame + "\r\n").encode()


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")
def test_the_docs_c_code_computes_the_same_checksums(tmp_path):
    code = re.search(r"```c\n(.*?)```", DOC, re.S).group(1)
    assert len(code.strip().splitlines()) <= 20
    main = code + r"""
#include <stdio.h>
#include <string.h>
int main(int argc, char **argv) {
    for (int i = 1; i < argc; i++) printf("%04X\n", pfc_crc16((const uint8_t *)argv[i], strlen(argv[i])));
    return 0;
}
"""
    (tmp_path / "crc.c").write_text(main)
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "crc"), str(tmp_path / "crc.c")], check=True)
    bodies = [f[1:].split("*")[0] for f in EXAMPLES] + ["123456789"]
    out = subprocess.run([str(tmp_path / "crc"), *bodies], capture_output=True, text=True, check=True).stdout.split()
    assert out == [f[1:].split("*")[1] for f in EXAMPLES] + ["29B1"]


def frames(n, start=0):
    return [encode("S", start + i, sensor_fields([100 + i] * 8, i % 8, [None] * 6 + [("wide", 2)]))
            for i in range(n)]


def test_clean_stream_in_any_chunking():
    data = b"".join(frames(50))
    rnd = random.Random(3)
    reader, got, i = FrameReader(), [], 0
    while i < len(data):
        n = rnd.randint(1, 40)
        got += reader.feed(data[i:i + n])
        i += n
    assert [seq for _, seq, _ in got] == list(range(50))
    assert reader.counters.as_dict() == {"frames": 50, "bad_crc": 0, "malformed": 0, "duplicates": 0, "noise_bytes": 0}
    assert parse_receiver(got[0][2][-1]) == {"beam": "wide", "id": 2} and parse_receiver("-") is None


def test_corrupted_truncated_duplicated_and_interleaved_frames_are_skipped():
    good = frames(6)
    corrupt = bytearray(good[1])
    corrupt[10] ^= 0x01                                   # one bit flipped
    stream = (b"garbage" + good[0] + bytes(corrupt) + good[2][:20]      # truncated by the next frame
              + good[3] + good[3]                                      # duplicated
              + good[4][:15] + encode("A", 9) + good[4][15:]           # interleaved with another sender
              + good[5])
    reader = FrameReader()
    got = reader.feed(stream)
    assert [(k, s) for k, s, _ in got] == [("S", 0), ("S", 3), ("A", 9), ("S", 5)]
    c = reader.counters
    assert (c.bad_crc, c.duplicates, c.malformed) == (1, 1, 2)   # malformed: frames 2 and 4, cut short
    # noise: the garbage, and the tail of frame 4 after the A frame (it has no `$` of its own)
    assert c.noise_bytes == len(b"garbage") + len(good[4]) - 15


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_random_damage_never_yields_a_frame_that_was_not_sent(data):
    sent = frames(20)
    stream = bytearray(b"".join(sent))
    for _ in range(data.draw(st.integers(0, 10))):
        i = data.draw(st.integers(0, len(stream) - 1))
        action = data.draw(st.sampled_from(["flip", "drop", "insert"]))
        if action == "flip":
            stream[i] ^= 1 << data.draw(st.integers(0, 7))
        elif action == "drop":
            del stream[i]
        else:
            stream.insert(i, data.draw(st.integers(0, 255)))
    reader = FrameReader()
    got = reader.feed(bytes(stream))
    originals = {(k, s, tuple(f)) for k, s, f in FrameReader().feed(b"".join(sent))}
    for frame in got:
        assert (frame[0], frame[1], tuple(frame[2])) in originals
    assert reader.counters.frames == len(got)


def test_over_a_real_pseudo_terminal_with_pyserial():
    master, slave = os.openpty()
    port = serial.Serial(os.ttyname(slave), 115200, timeout=0.3)
    try:
        sent = frames(30)
        damaged = 12                                   # noise lands inside this frame
        data = b"".join(sent[:damaged]) + sent[damaged][:9] + b"\x00\xffnoise" + sent[damaged][9:] + \
            b"".join(sent[damaged + 1:])
        os.write(master, data)
        reader, got = FrameReader(), []
        while True:
            chunk = port.read(512)
            if not chunk:
                break
            got += reader.feed(chunk)
        assert [s for _, s, _ in got] == [i for i in range(30) if i != damaged]
        assert reader.counters.bad_crc + reader.counters.malformed == 1
    finally:
        port.close()
        os.close(master)
        os.close(slave)


def test_over_pyserial_loop_url():
    port = serial.serial_for_url("loop://", timeout=0.2)
    port.write(b"".join(frames(5)))
    reader = FrameReader()
    got = reader.feed(port.read(2000))
    assert [s for _, s, _ in got] == [0, 1, 2, 3, 4]


def test_a_receiver_reports_every_landmark_it_heard_and_the_controller_keeps_the_legs():
    from pfc.runtime.protocol import receiver_field
    assert receiver_field(None) == "-" and receiver_field(("short", 3)) == "S3"
    field = receiver_field([("wide", 1), ("short", 2)])
    assert field == "W1+S2"
    assert parse_receiver(field) == [{"beam": "wide", "id": 1}, {"beam": "short", "id": 2}]
    for bad in ("W1+", "+S2", "W1+X2", "W" + "9" * 11):
        with pytest.raises(ValueError):
            parse_receiver(bad)


# ---------------------------------------------------------------- issue 13: the reader as the document says

def frame_bytes(body: str, crc: str | None = None) -> bytes:
    return b"$" + body.encode() + b"*" + (crc or "%04X" % crc16(body.encode())).encode() + b"\r\n"


def test_a_frame_longer_than_160_bytes_is_rejected_even_when_it_arrives_in_one_read():
    """Found in review: the limit held only while no line end was buffered."""
    long = "S,1," + "9" * 400
    r = FrameReader()
    assert r.feed(frame_bytes(long) + frame_bytes("S,2,5")) == [("S", 2, ["5"])]
    # the whole long frame is dropped, to its line end: none of it is left to count as noise
    assert (r.counters.malformed, r.counters.frames, r.counters.noise_bytes) == (1, 1, 0)
    # exactly 160 bytes from `$` to the line end passes, 161 and 162 do not
    body = "S,3," + "1" * (160 - len("$S,3,*XXXX\r\n"))
    assert len(frame_bytes(body)) == 160 and FrameReader().feed(frame_bytes(body)) != []
    assert FrameReader().feed(frame_bytes(body + "1")) == [] and FrameReader().feed(frame_bytes(body + "11")) == []


def test_an_unended_frame_is_dropped_as_soon_as_it_passes_160_bytes():
    """The buffer never holds more than a frame: noise with no line end is not kept waiting."""
    r = FrameReader()
    assert r.feed(b"$" + b"x" * 300) == [] and r.counters.malformed == 1 and len(r.buffer) == 0
    assert r.feed(frame_bytes("S,1,5")) == [("S", 1, ["5"])]
    # 159 bytes may still end as a frame of 160; 160 with no line end cannot
    r = FrameReader()
    assert r.feed(b"$" + b"x" * 158) == [] and r.counters.malformed == 0
    assert r.feed(b"x") == [] and r.counters.malformed == 1 and len(r.buffer) == 0


def test_a_frame_cut_short_by_a_new_one_is_counted_at_once_even_before_a_line_end():
    """`$S,1` then a new `$`: the first is malformed now, and the second, growing past 160 bytes
    with no line end, is a second malformed frame."""
    r = FrameReader()
    assert r.feed(b"$S,1$" + b"x" * 20) == [] and r.counters.malformed == 1
    assert r.feed(b"x" * 200) == [] and r.counters.malformed == 2 and r.counters.noise_bytes == 0


def test_the_protocol_version_is_the_documents():
    from pfc.runtime import protocol

    assert DOC.splitlines()[0] == f"# pfc wire protocol, version {protocol.VERSION}"


@pytest.mark.parametrize("crc", ["29b1", "29B", "29B11", "+9B1", "29 1"])
def test_a_crc_must_be_four_upper_case_hex_digits(crc):
    r = FrameReader()
    body = "S,4,75"
    good = "%04X" % crc16(body.encode())
    assert r.feed(frame_bytes(body, good.lower() if crc == "29b1" else crc)) == []
    assert (r.counters.malformed, r.counters.bad_crc) == (1, 0)       # not a CRC at all, so not a wrong one


@pytest.mark.parametrize("field", [" 75", "75 ", "1_0_0", "+5", "0x10", "", "-", "1234567890", "٣", "7.5", "--1"])
def test_a_number_field_is_an_optional_minus_and_one_to_nine_digits(field):
    from pfc.runtime.drivers import FrameError, integer
    with pytest.raises(FrameError):
        integer(field)


@pytest.mark.parametrize("field, value", [("0", 0), ("-1", -1), ("007", 7), ("999999999", 999999999)])
def test_number_fields_the_document_allows(field, value):
    from pfc.runtime.drivers import integer
    assert integer(field) == value


# the paper's sensors as a compiled package's tables describe them (name, kind, count, ...)
TABLES = SimpleNamespace(SENSORS=(("dist", "distance", 8, None, None), ("heading", "compass", 1, None, None),
                                  ("ir", "landmark", 7, None, None)),
                         SENSOR_RANGES=[(10, 80), None, None])
PROFILE = {"sensors": {"frame": ["dist", "heading", "ir"]},
           "calibration": {"dist": {"a": 2034, "b": 50, "c": 4.5}, "heading": {"scale": 45, "offset": 0}}}
GOOD = ["107"] * 8 + ["2"] + ["-"] * 6 + ["W3"]        # 107: 2034 / 57 - 4.5 = 31.2 cm


def test_a_valid_frame_calibrates_and_the_range_is_enforced():
    from pfc.runtime.drivers import calibrate
    r = calibrate(PROFILE, TABLES, GOOD)
    assert [round(d, 1) for d in r["dist"]] == [31.2] * 8 and r["heading"] == 90
    assert r["ir"][-1] == {"beam": "wide", "id": 3} and r["ir"][0] is None
    # 52 counts: 2034 / 2 - 4.5 = 1012.5 cm, beyond the 80 cm range: the range's end + 1
    # 255 counts: 2034 / 205 - 4.5 = 5.4 cm, nearer than the 10 cm minimum: the minimum
    r = calibrate(PROFILE, TABLES, ["52"] + ["255"] + GOOD[2:])
    assert r["dist"][:2] == [81, 10]


@pytest.mark.parametrize("position, field, why", [
    (0, "0", "no distance"), (0, "-1", "no distance"), (3, "50", "no distance"),      # at or below b: fault codes
    (7, "999999999", "no distance"),          # calibrates to -4.5 cm
    (8, "-1", "outside its 8 sectors"), (8, "8", "outside its 8 sectors"),
    (9, "X3", "ir"), (2, " 75", "not a number field"), (2, "1_0_0", "not a number field"),
])
def test_an_invalid_element_makes_the_whole_frame_invalid_never_far(position, field, why):
    from pfc.runtime.drivers import FrameError, calibrate
    fields = list(GOOD)
    fields[position] = field
    with pytest.raises(FrameError, match=re.escape(why)):
        calibrate(PROFILE, TABLES, fields)


@pytest.mark.parametrize("fields", [["5"], GOOD[:-1], GOOD + ["-"], []])
def test_a_frame_with_the_wrong_number_of_fields_is_invalid(fields):
    from pfc.runtime.drivers import FrameError, calibrate
    with pytest.raises(FrameError, match="fields, the profile expects 16"):
        calibrate(PROFILE, TABLES, fields)


def test_a_star_inside_the_fields_or_a_second_carriage_return_is_malformed():
    """Found by attack: `*` was allowed inside a field (the CRC taken after the last one) and any
    number of `\r` before the line end was stripped; the document allows one `*` and one `\r`."""
    for data in (frame_bytes("S,1,5*7"), frame_bytes("S,2,5")[:-2] + b"\r\r\n"):
        r = FrameReader()
        assert r.feed(data) == [] and r.counters.malformed == 1, data
    assert FrameReader().feed(frame_bytes("S,3,5")[:-2] + b"\n") == [("S", 3, ["5"])]     # a bare `\n` is fine


def test_a_compass_value_one_past_its_sectors_is_refused_whatever_the_float_rounding():
    """Found by attack: with 39 sectors (scale 360/39), 39 × scale is 359.99999999999994 < 360,
    so the value one past the last sector was accepted."""
    from pfc.runtime.drivers import FrameError, calibrate
    profile = {"sensors": PROFILE["sensors"],
               "calibration": dict(PROFILE["calibration"], heading={"scale": 360 / 39, "offset": 0})}
    assert calibrate(profile, TABLES, GOOD[:8] + ["38"] + GOOD[9:])["heading"] == pytest.approx(350.77, abs=0.01)
    with pytest.raises(FrameError, match="outside its 39 sectors"):
        calibrate(profile, TABLES, GOOD[:8] + ["39"] + GOOD[9:])


@pytest.mark.parametrize("body", ["X,1,5", "SS,1,5", "S,123456,5", "S,000001,5", "S,65536,5", "S,99999,5", "S,,5",
                                  "S, 1,5", "S,1,\t5", "S,1,5\x7f", "S", ""])
def test_a_frame_outside_the_documented_layout_is_malformed(body):
    """Type S, C or A; a sequence number of 1 to 5 digits below 65536; printable ASCII fields."""
    r = FrameReader()
    assert r.feed(frame_bytes(body)) == [] and r.counters.malformed == 1
    assert r.feed(frame_bytes("S,65535,5")) == [("S", 65535, ["5"])]
    assert r.feed(frame_bytes("S,00007,5")) == [("S", 7, ["5"])]          # five digits, leading zeros
    assert r.feed(frame_bytes("A,8, ~")) == [("A", 8, [" ~"])]              # printable ASCII: space to tilde
    assert r.feed(frame_bytes("A,9")) == [("A", 9, [])]                      # no fields at all


def test_a_repeated_sequence_number_is_a_duplicate_however_large():
    r = FrameReader()
    frames = [frame_bytes("S,40000,5"), frame_bytes("S,40000,5"), frame_bytes("C,40000,5"), frame_bytes("S,40001,5")]
    assert r.feed(b"".join(frames)) == [("S", 40000, ["5"]), ("C", 40000, ["5"]), ("S", 40001, ["5"])]
    assert r.counters.duplicates == 1


@pytest.mark.parametrize("field, seen", [
    ("-", None), ("W3", {"beam": "wide", "id": 3}), ("S12", {"beam": "short", "id": 12}),
    ("W" + "9" * 10, {"beam": "wide", "id": 9_999_999_999}),                 # 11 characters: the longest
    ("S12+W3", [{"beam": "short", "id": 12}, {"beam": "wide", "id": 3}]),
])
def test_a_receiver_field_reads_as_the_document_says(field, seen):
    from pfc.runtime.protocol import receiver_field

    assert parse_receiver(field) == seen
    pairs = None if seen is None else [(x["beam"], x["id"]) for x in (seen if isinstance(seen, list) else [seen])]
    # and back, with beam names made at run time (as read from a file), not literals
    made = None if pairs is None else [("".join(beam), n) for beam, n in pairs]
    assert receiver_field(made[0] if made and len(made) == 1 else made) == field


@pytest.mark.parametrize("field", ["", "W", "X3", "W-1", "W" + "9" * 11, "W3+", "w3", "W3+-"])
def test_a_malformed_receiver_field_is_refused(field):
    with pytest.raises(ValueError, match="bad receiver field"):
        parse_receiver(field)


def test_a_lone_dollar_before_a_frame_costs_only_itself():
    r = FrameReader()
    assert r.feed(b"$" + frame_bytes("S,1,5")) == [("S", 1, ["5"])] and r.counters.malformed == 1
