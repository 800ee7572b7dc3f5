"""Reference serialisations for test_wire.py, run as a subprocess.

Fast-CDR does not write its alignment padding: those bytes are whatever the
freshly allocated buffer held, so ``serialize_message`` output differs from
call to call in exactly those bytes.  This process is started with glibc's
malloc perturbation on and the per-thread cache off
(``GLIBC_TUNABLES=glibc.malloc.tcache_count=0:glibc.malloc.perturb=255``),
which fills every allocation with zeros, so its serialisations are
deterministic and comparable byte for byte.  It checks that on a message of
known layout before anything else.

stdin: a pickled list of cases ``(builder, kwargs, data, frame)``: build the
message with ``messages.<builder>(**kwargs)`` (``frame``, if not None,
replaces its header frame id), serialise it, and deserialise ``data`` (the
codec bytes) as the same type and serialise that again.
stdout: a pickled list of ``(reference bytes, round-trip bytes, round-trip
message == reference message)`` or ``("error", text)`` per case.
"""
from __future__ import annotations

import pickle
import sys

from rclpy.serialization import deserialize_message, serialize_message
from geometry_msgs.msg import Pose, PoseArray
from std_msgs.msg import Float64

from bearingless_ros.ros import messages

# PoseArray, frame id "ab", one identity pose: padding at offsets 19 and 24-27
# (the string ends at payload offset 15; the count is 4-aligned at 16; the
# float64s 8-aligned at 24).  With the perturbation in effect it reads zero.
_KNOWN = bytes.fromhex("00010000000000000000000003000000616200000100000000000000"
                       + "00" * 48 + "000000000000f03f")


def _builder(name):
    if name == "float64":
        return lambda value: Float64(data=float(value))
    return getattr(messages, name)


def main() -> int:
    probe = PoseArray()
    probe.header.frame_id = "ab"
    probe.poses = [Pose()]
    if serialize_message(probe) != _KNOWN:
        print("rclpy_reference: malloc perturbation not in effect (padding bytes are not zero): "
              f"{serialize_message(probe).hex()}", file=sys.stderr)
        return 3
    cases = pickle.load(sys.stdin.buffer)
    out = []
    for builder, kwargs, data, frame in cases:
        try:
            ref = _builder(builder)(**kwargs)
            if frame is not None:
                ref.header.frame_id = frame
            ref_bytes = serialize_message(ref)
            back = deserialize_message(data, type(ref))
            out.append((ref_bytes, serialize_message(back), back == ref))
        except Exception as exc:  # noqa: BLE001 - reported to the test with the case
            out.append(("error", f"{type(exc).__name__}: {exc}"))
    pickle.dump(out, sys.stdout.buffer)
    return 0


if __name__ == "__main__":
    sys.exit(main())
