"""Run many independent grid points: on this machine's cores or on a Dask cluster, resumably.

:func:`run_sweep` calls ``function(*args)`` for every entry of ``tasks``, in chunks,
on local worker processes (``concurrent.futures``) or on an existing Dask
``distributed`` cluster (``dask=ADDRESS`` or a ``distributed.Client``; the
package is an optional extra, ``pip install 'singingbowl[cluster]'``). Each
result is stored by its task index, so the results do not depend on the number
of workers or the order they finish in.

Resuming: with ``partial=PATH`` every finished chunk is appended to a JSON-lines
file at once. The first line holds ``key`` (what the sweep is: its grid, its
bowl, its settings); a later run with the same key reads the results already
there and runs only the rest; a file for another sweep is an error, not a silent
mix. A line cut short by a kill is ignored.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait


class SweepError(ValueError):
    """A partial-results file that belongs to another sweep, or a cluster that cannot be used."""


def _run_chunk(function, chunk):
    return [(i, function(*args)) for i, args in chunk]


def read_partial(path, key, check=None):
    """The results ``{index: result}`` stored in the partial file at ``path`` for the sweep ``key``
    (empty when there is no file). A line that is not a result (cut short by a kill, edited,
    or refused by ``check(index, result)``) is left out: that point is run again."""
    if not path or not os.path.exists(path):
        return {}
    done = {}
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().split("\n")
        head = json.loads(lines[0])
        if not isinstance(head, dict):
            raise ValueError(head)
    except (ValueError, IndexError, OSError):  # not UTF-8, not JSON, not ours
        raise SweepError(f"{path}: not a partial sweep file (its first line is not the sweep's key); "
                         "remove it to start again") from None
    if head.get("key") != key:
        raise SweepError(f"{path}: holds the partial results of another sweep (another grid, bowl or setting); "
                         "remove it or give another file")
    for line in lines[1:]:
        try:
            entry = json.loads(line)
            i, r = entry["i"], entry["r"]
        except (json.JSONDecodeError, TypeError, KeyError):
            continue  # the line a kill cut short, or not one of ours
        if isinstance(i, int) and (check is None or check(i, r)):
            done[i] = r
    return done


def run_sweep(function, tasks, *, workers=None, chunk_size=1, progress=None, partial=None, key=None, dask=None,
              check=None):
    """``[function(*args) for args in tasks]``, on ``workers`` local processes (default: every
    core; 1: in this process) or on the Dask cluster ``dask``.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled to the workers); its results must be
        JSON-serialisable when ``partial`` is given.
    tasks : list of tuple
        The arguments of each call.
    chunk_size : int
        Tasks per job sent to a worker.
    progress : callable, optional
        ``progress(done, total)`` as chunks finish (resumed results count as done).
    partial : str, optional
        The resumable JSON-lines file (see the module's docstring); removed by the caller
        when the sweep is complete, if it wants.
    key : dict
        What the sweep is (JSON-serialisable), checked against the partial file.
    dask : str or distributed.Client, optional
        A scheduler address (``tcp://host:8786``) or a client.
    check : callable, optional
        ``check(index, result)``: whether a result read back from ``partial`` has the shape of
        that task's result (others are run again).
    """
    total = len(tasks)
    results = [None] * total
    done = read_partial(partial, key, check)
    for i, r in done.items():
        if 0 <= i < total:
            results[i] = r
    todo = [(i, args) for i, args in enumerate(tasks) if i not in done]
    chunks = [todo[k:k + chunk_size] for k in range(0, len(todo), max(1, chunk_size))]
    log = _open_log(partial, key) if partial else None
    count = total - len(todo)
    if progress:
        progress(count, total)

    def finished(pairs):
        nonlocal count
        for i, r in pairs:
            results[i] = r
        if log:
            log.write("".join(json.dumps({"i": i, "r": r}) + "\n" for i, r in pairs))
            log.flush()
        count += len(pairs)
        if progress:
            progress(count, total)

    try:
        if dask is not None:
            _on_dask(dask, function, chunks, finished)
        elif (workers or os.cpu_count() or 1) == 1 or len(chunks) <= 1:
            for chunk in chunks:
                finished(_run_chunk(function, chunk))
        else:
            with ProcessPoolExecutor(min(workers or os.cpu_count() or 1, len(chunks))) as pool:
                pending = {pool.submit(_run_chunk, function, c) for c in chunks}
                while pending:
                    ready, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in ready:
                        finished(fut.result())
    finally:
        if log:
            log.close()
    return results


def _open_log(path, key):
    fresh = not os.path.exists(path)
    log = open(path, "a", encoding="utf-8")
    if fresh:
        log.write(json.dumps({"key": key}) + "\n")
        log.flush()
    return log


def _on_dask(dask, function, chunks, finished):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError("--dask needs the distributed package: pip install 'singingbowl[cluster]'") from None
    own = not isinstance(dask, Client)
    try:
        client = Client(dask, timeout="5s") if own else dask
    except (OSError, TimeoutError) as exc:
        raise SweepError(f"--dask {dask}: no Dask scheduler answers there ({exc})") from None
    try:
        futures = client.map(_run_chunk, [function] * len(chunks), chunks, pure=False)
        for fut in as_completed(futures):
            finished(fut.result())
    finally:
        if own:
            client.close()
