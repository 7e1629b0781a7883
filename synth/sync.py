"""Memory ordering between the control threads and the audio block.

Producers (OSC, MIDI, a score) write a command's payload, or a preset into a
free slot, and then publish it by advancing a counter; the audio block reads
the counter and then the payload. On x86 stores are seen in program order,
but not on ARM (Apple silicon, Raspberry Pi): there a reader can see the new
counter before the payload. :func:`fence` is a full memory barrier (LLVM
``fence seq_cst``) placed between the payload and the counter on both sides.
"""

from __future__ import annotations

from numba import njit, types
from numba.extending import intrinsic


@intrinsic
def _fence(typingctx):
    def codegen(context, builder, signature, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()

    return types.void(), codegen


@njit(inline="always")
def fence():
    """A full memory barrier (compiled code only)."""
    _fence()


@njit(cache=True)
def publish_command(cmds, ring, code, voice, value) -> bool:
    """Write a command into the ring and publish it (one producer at a time:
    the caller holds the producers' lock). Returns False when the ring is full."""
    written = ring[0]
    fence()  # see the block's latest read counter
    if written - ring[1] >= cmds.shape[0]:
        return False
    k = written % cmds.shape[0]
    cmds[k, 0] = code
    cmds[k, 1] = voice
    cmds[k, 2] = value
    fence()  # the payload (and any slot filled before) is visible before the counter
    ring[0] = written + 1
    return True


@njit(cache=True)
def claim_slot(slot_busy) -> int:
    """A free preset slot, marked busy, or -1 when every slot is in use."""
    fence()  # see the block's latest releases
    for s in range(slot_busy.shape[0]):
        if slot_busy[s] == 0:
            slot_busy[s] = 1
            return s
    return -1
