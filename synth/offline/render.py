"""Offline rendering: a simulation to a WAV/FLAC file and a diagnostics archive.

Gain convention (documented, no silent normalisation): a file sample is
``10**(gain_db / 20) * listener`` with the listener signal in m/s, so at the
default 0 dB full scale (1.0) is a weighted radial rim velocity of 1 m/s. A
singing Bowl 2 peaks near 0.5 m/s. ``normalize=True`` instead scales the peak to
-1 dBFS and says so.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: the longest render, s: --seconds, a score's duration_s, a MIDI file played whole
MAX_SECONDS = 3600.0
FORMATS = {"float": "FLOAT", "pcm24": "PCM_24", "pcm16": "PCM_16"}
_SUBTYPE_TEXT = {"FLOAT": "32-bit float", "PCM_24": "24-bit integer", "PCM_16": "16-bit integer"}


@dataclass(frozen=True)
class Written:
    """What :func:`write_stream` wrote."""

    gain: float  # linear gain applied, full scale per m/s
    peak: float  # largest sample before any clipping (linear, 1.0 = full scale)
    frames: int  # samples per channel
    container: str  # "WAV" or "FLAC"
    subtype: str  # libsndfile's sample format: "FLOAT", "PCM_24", "PCM_16"
    clipped: int  # samples above full scale (clipped in an integer format, kept in float)

    @property
    def format_text(self) -> str:
        """The file's real format, e.g. ``"WAV 32-bit float"``."""
        return f"{self.container} {_SUBTYPE_TEXT[self.subtype]}"


def file_format(path, fmt=None):
    """``(container, subtype)`` for ``path`` and ``--format`` (None: float for WAV, 24-bit for FLAC).
    FLAC holds integer samples only: float is an error that says what to choose."""
    container = "FLAC" if str(path).lower().endswith(".flac") else "WAV"
    if fmt is None:
        fmt = "pcm24" if container == "FLAC" else "float"
    if fmt not in FORMATS:
        raise RenderError(f"format: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if container == "FLAC" and fmt == "float":
        raise RenderError(f"{path}: FLAC holds integer samples only: use --format pcm24 or pcm16, or a .wav file "
                          "for 32-bit float")
    return container, FORMATS[fmt]


class RenderError(RuntimeError):
    """A render that cannot be written; the message says why."""


def check_output_path(path, option="OUT") -> Path:
    """The output's folder exists and is writable, and the path is not a folder: checked before any
    work starts, so that a long render never fails at its end for a typo in a folder name."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise RenderError(f"{option} {path}: is a folder, not a file")
    if not folder.is_dir():
        raise RenderError(f"{option} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RenderError(f"{option} {path}: the folder {folder} is not writable")
    return path


def temporary_beside(path) -> Path:
    """A temporary file name in the target's folder (renamed onto the target when complete)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}.partial{path.suffix}")


def replace_atomically(tmp, path) -> None:
    os.replace(tmp, path)


def write_diagnostics(path, result) -> None:
    """Save a :class:`singingbowl.SimulationResult` as a ``.npz`` archive.

    Holds ``t`` (s), ``listener`` (channels x samples, m/s), every diagnostic
    row (names and units in :data:`singingbowl.layout.DIAG_NAMES`), and the
    parameters of the run as ``param_<name>``.
    """
    arrays = {"t": result.t, "listener": result.listener, "sample_rate": np.float64(result.sample_rate)}
    arrays.update(result.diagnostics)
    for key, value in result.parameters.items():
        arrays[f"param_{key}"] = np.asarray(value)
    tmp = temporary_beside(path).with_suffix(".npz")
    try:
        np.savez_compressed(tmp, **arrays)
        replace_atomically(tmp, path)
    except OSError as exc:
        raise RenderError(f"{path}: cannot write diagnostics: {exc.strerror}") from None
    finally:
        if tmp.exists():
            tmp.unlink()


def write_stream(path, blocks, sample_rate, channels, *, fmt=None, gain_db=0.0, normalize=False,
                 log=None) -> Written:
    """Write listener blocks (each channels x samples, m/s) to ``path`` as they come, in constant memory.

    The file is written to a temporary file beside ``path`` and renamed when complete. With
    ``normalize`` the blocks go to a temporary float file first and are scaled in a second
    pass (the peak is known only at the end). Samples above full scale are reported on
    ``log``, in any format: an integer file clips them, a float file keeps them (and a
    player or a DAW reading it as integer samples clips them).

    Parameters
    ----------
    fmt : {"float", "pcm24", "pcm16"}, optional
        Sample format; default: 32-bit float for WAV, 24-bit for FLAC (:func:`file_format`).

    Returns
    -------
    Written
    """
    import soundfile as sf

    path = str(path)
    container, subtype = file_format(path, fmt)
    rate = int(round(sample_rate))
    tmp = temporary_beside(path)
    raw = tmp.with_name(tmp.name + ".raw.wav")
    try:
        if normalize:
            peak, written, _ = _write_blocks(sf, raw, blocks, rate, channels, "FLOAT", "WAV", 1.0)
            gain = 10 ** (-1 / 20) / peak if peak > 0 else 1.0
            with sf.SoundFile(os.fsencode(raw)) as src:
                scaled = (block.T for block in src.blocks(blocksize=48000, always_2d=True))
                peak, _, clipped = _write_blocks(sf, tmp, scaled, rate, channels, subtype, container, gain)
        else:
            gain = 10 ** (gain_db / 20)
            peak, written, clipped = _write_blocks(sf, tmp, blocks, rate, channels, subtype, container, gain)
        replace_atomically(tmp, path)
    except (RuntimeError, OSError, sf.LibsndfileError) as exc:
        raise RenderError(f"{path}: cannot write audio: {exc}") from None
    finally:
        for f in (tmp, raw):
            if f.exists():
                f.unlink()  # an error or an interrupt leaves no partial file
    result = Written(gain, peak, written, container, subtype, clipped)
    if clipped:
        kept = ("kept in the float file, but a player or a DAW reading integer samples clips them"
                if subtype == "FLOAT" else f"clipped in {result.format_text}")
        print(f"warning: peak {20 * np.log10(peak):+.1f} dBFS: {clipped} samples above full scale, {kept}; "
              "lower --gain-db or use --normalize", file=log or sys.stderr)
    return result


def _write_blocks(sf, path, blocks, rate, channels, subtype, container, gain):
    """Scale and write the blocks. The producer only copies each block (they are reused) and
    goes on computing the next (the kernel releases the GIL); a second thread scales, checks
    (non-finite samples to 0, the peak), clips for PCM and writes, on the other core."""
    import queue
    import threading

    pcm = subtype != "FLOAT"
    todo = queue.Queue(maxsize=4)
    spare = queue.SimpleQueue()  # copies the writer is done with, to be filled again (no allocation per block)
    failure = []
    peaks = [0.0]
    over = [0]  # samples above full scale

    def writer(out):
        while True:
            block = todo.get()
            if block is None:
                return
            if failure:
                continue
            try:
                x = np.multiply(block.T, gain, dtype=np.float32)
                if not np.isfinite(x).all():
                    np.nan_to_num(x, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
                if x.size:
                    peak = max(float(x.max()), -float(x.min()))
                    peaks[0] = max(peaks[0], peak)
                    if peak > 1.0:
                        over[0] += int(np.count_nonzero(np.abs(x) > 1.0))
                if pcm:
                    np.clip(x, -1.0, 1.0, out=x)
                out.write(x)
                spare.put(block)
            except Exception as exc:  # noqa: BLE001 - handed to the producer
                failure.append(exc)

    written = 0
    # the name as bytes: a file name that is not UTF-8 (Python holds it with surrogate escapes) is still a
    # file name, which soundfile's own encoding of a str refuses
    with sf.SoundFile(os.fsencode(path), "w", rate, channels, subtype=subtype, format=container) as out:
        _no_peak_chunk(sf, out)
        thread = threading.Thread(target=writer, args=(out,), name="singingbowl-writer", daemon=True)
        thread.start()
        try:
            for block in blocks:
                block = np.asarray(block)
                copy = None
                while copy is None and not spare.empty():
                    copy = spare.get()
                    if copy.shape != block.shape or copy.dtype != block.dtype:
                        copy = None  # the last, shorter block
                if copy is None:
                    copy = np.empty_like(block)
                np.copyto(copy, block)  # the producer reuses its arrays
                todo.put(copy)
                written += block.shape[1]
                if failure:
                    break
        finally:
            todo.put(None)
            thread.join()
    if failure:
        raise failure[0]
    return peaks[0], written, over[0]


SFC_SET_ADD_PEAK_CHUNK = 0x1050  # libsndfile's sf_command code (sndfile.h)


def _no_peak_chunk(sf, out) -> None:
    """Tell libsndfile not to keep the optional PEAK chunk of a float file: it scans every sample
    for it, which costs 3/4 of writing a float WAV (the peak is measured here anyway). Through
    soundfile's handle to libsndfile; where that is not there, the file keeps its PEAK chunk."""
    try:
        sf._snd.sf_command(out._file, SFC_SET_ADD_PEAK_CHUNK, sf._ffi.NULL, 0)
    except AttributeError:
        pass
