"""Command codes and control-array layout shared by the instrument's threads and its compiled block.

Control threads (MIDI, OSC, a GUI, a score) never touch a voice's physics
state. They post commands ``(code, voice, value)`` into a ring buffer; the
audio block drains the ring at its start, so a command takes effect at the
next block start (live) or exactly where the offline renderer splits a block.
"""

# --- commands -------------------------------------------------------------
CMD_FORCE = 1  # value: target normal force, N
CMD_SPEED = 2  # value: target puja speed, m/s (signed)
CMD_SIDE = 3  # value: +1 external, -1 internal (lift, move round the rim, press again)
CMD_PRESS = 4  # put the puja on the rim and push with the target force
CMD_LIFT = 5  # value: how long the lift takes, s (0: LIFT_S); ease the force off and lift the puja
CMD_STRIKE = 6  # value: strike speed, m/s (adds to the motion of a ringing bowl)
CMD_LOAD = 7  # value: preset slot; fade the voice out, load the slot, reset the voice
CMD_GAIN = 8  # value: master gain, linear
CMD_PANIC = 9  # every voice: fade out, lift and reset
CMD_LISTENER = 10  # voice: output channel, value: its listener azimuth, rad
CMD_ANGLE = 11  # value: contact angle in the bowl's frame, rad (taken while the puja is off the rim)
CMD_BEND = 12  # value: the voice's pitch as a ratio to its preset's (every modal frequency scaled; 1: unbent)

RING_SIZE = 4096  # commands; a producer that finds it full drops and counts

# --- per-voice control columns: ctrl[voice, column] ---------------------------
(
    K_FORCE_T,  # target force, N
    K_FORCE,  # smoothed force, N
    K_SPEED_T,  # target speed, m/s
    K_SPEED,  # smoothed speed, m/s
    K_PRESSED,  # 1: the player wants the puja on the rim
    K_ON_RIM,  # 1: the puja is on the rim (pushing), 0: lifted
    K_PHASE,  # PHASE_* below
    K_PHASE_LEFT,  # samples left in the phase
    K_SIDE_T,  # wanted side, +1 / -1
    K_VGAIN,  # voice gain (fades), smoothed
    K_VGAIN_T,  # voice gain target
    K_RESETS,  # times this voice went unstable and was reset
    K_PEND_STRIKE,  # strike speed waiting for a preset load to finish, m/s
    K_ANGLE,  # contact angle the voice returns to after a load or reset, rad
    K_EASE_LEFT,  # samples left of the slow ease-on of the force after a press on a ringing bowl
    K_BEND,  # the ratio the voice's modal frequencies are bent by from its preset's (1: none)
    K_LIFT_A,  # N a sample: the force ramps down by this much through the lift, to 0 at its end
    K_ENERGY,  # the voice's modal energy at the end of the last block, J (for a panel's meters)
) = range(18)
N_CTRL = 18

PHASE_PLAY = 0.0
PHASE_LIFTING = 1.0  # force easing off before the puja leaves the rim
PHASE_FADING = 2.0  # voice fading out before a preset load or a panic reset

# --- global controls: glob[index] ---------------------------------------------
(
    G_GAIN_T,  # master gain target, linear
    G_GAIN,  # smoothed master gain
    G_A_FORCE,  # one-pole coefficients per sample
    G_A_SPEED,
    G_A_GAIN,
    G_LIFT_SAMPLES,  # length of a lift (force easing off), samples
    G_FADE_SAMPLES,  # length of a fade before a load, samples
    G_GAP_M,  # how far a lifted puja is held from the rim, m
    G_CLIP,  # output limit (absolute value)
    G_A_EASE,  # one-pole coefficient of the force's ease-on after a press on a ringing bowl
    G_PEAK_0,  # output meters of channels 0 and 1, written by the block for a panel to read: peak
    G_PEAK_1,  # (|sample|, falling with METER_S), and mean square (smoothed over METER_S)
    G_MS_0,
    G_MS_1,
) = range(14)
N_GLOB = 14
METER_S = 0.3  # time constant of the output meters' fall and smoothing, s

# --- statistics: stats[index] (int64) ----------------------------------------
(
    S_BLOCKS,
    S_FRAMES,
    S_XRUNS,  # reported by the audio device
    S_RESETS,  # unstable voices muted and reset
    S_CLIPPED,  # output samples limited
    S_NONFINITE,  # output samples that were not finite (replaced by 0)
    S_DROPPED,  # commands dropped because the ring was full
    S_BAD_COMMANDS,  # commands with an unknown code or voice
    S_CALLBACK_TID,  # thread id of the real-time callback (set on its first call)
    S_XRUN_FLAGGED,  # 1: the last callback was flagged by the device (one xrun flags every callback of its period)
) = range(10)
N_STATS = 10
