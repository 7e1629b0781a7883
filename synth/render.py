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
from pathlib import Path

import numpy as np

FORMATS = {"float": "FLOAT", "pcm24": "PCM_24", "pcm16": "PCM_16"}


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


def write_stream(path, blocks, sample_rate, channels, *, fmt="float", gain_db=0.0, normalize=False, log=sys.stderr):
    """Write listener blocks (each channels x samples, m/s) to ``path`` as they come, in constant memory.

    The file is written to a temporary file beside ``path`` and renamed when complete. With
    ``normalize`` the blocks go to a temporary float file first and are scaled in a second
    pass (the peak is known only at the end).

    Returns
    -------
    (float, float, int)
        The linear gain applied (full scale per m/s), the peak of the file (linear), and
        the number of samples written per channel.
    """
    import soundfile as sf

    if fmt not in FORMATS:
        raise RenderError(f"format: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    path = str(path)
    container = "FLAC" if path.lower().endswith(".flac") else "WAV"
    subtype = FORMATS[fmt]
    if container == "FLAC" and subtype == "FLOAT":
        subtype = "PCM_24"
    rate = int(round(sample_rate))
    tmp = temporary_beside(path)
    raw = tmp.with_name(tmp.name + ".raw.wav")
    try:
        if normalize:
            peak, written = _write_blocks(sf, raw, blocks, rate, channels, "FLOAT", "WAV", 1.0)
            gain = 10 ** (-1 / 20) / peak if peak > 0 else 1.0
            with sf.SoundFile(str(raw)) as src:
                scaled = (block.T for block in src.blocks(blocksize=48000, always_2d=True))
                peak, _ = _write_blocks(sf, tmp, scaled, rate, channels, subtype, container, gain)
        else:
            gain = 10 ** (gain_db / 20)
            peak, written = _write_blocks(sf, tmp, blocks, rate, channels, subtype, container, gain)
        replace_atomically(tmp, path)
    except (RuntimeError, OSError, sf.LibsndfileError) as exc:
        raise RenderError(f"{path}: cannot write audio: {exc}") from None
    finally:
        for f in (tmp, raw):
            if f.exists():
                f.unlink()  # an error or an interrupt leaves no partial file
    if subtype != "FLOAT" and peak > 1.0:
        print(f"warning: peak {20 * np.log10(peak):.1f} dBFS clipped in {fmt}; lower --gain-db or use --normalize",
              file=log)
    return gain, peak, written


def _write_blocks(sf, path, blocks, rate, channels, subtype, container, gain):
    """Scale and write the blocks; the file is written by a second thread while the next block
    is computed (the kernel releases the GIL), so writing costs the render next to nothing."""
    import queue
    import threading

    pcm = subtype != "FLOAT"
    todo = queue.Queue(maxsize=4)
    failure = []

    def writer(out):
        while True:
            x = todo.get()
            if x is None:
                return
            try:
                out.write(x)
            except Exception as exc:  # noqa: BLE001 - handed to the producer
                failure.append(exc)

    peak = 0.0
    written = 0
    with sf.SoundFile(str(path), "w", rate, channels, subtype=subtype, format=container) as out:
        thread = threading.Thread(target=writer, args=(out,), name="singingbowl-writer", daemon=True)
        thread.start()
        try:
            for block in blocks:
                x = np.multiply(np.asarray(block).T, gain, dtype=np.float32)  # a copy: blocks are reused
                if not np.isfinite(x).all():
                    np.nan_to_num(x, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
                if x.size:
                    peak = max(peak, float(x.max()), -float(x.min()))
                if pcm:
                    np.clip(x, -1.0, 1.0, out=x)
                todo.put(x)
                written += x.shape[0]
                if failure:
                    break
        finally:
            todo.put(None)
            thread.join()
    if failure:
        raise failure[0]
    return peak, written
