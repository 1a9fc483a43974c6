"""Run a study: every sample is a task on dask.distributed.

By default an in-process :class:`distributed.LocalCluster` sized to the machine
(one single-threaded worker process per core: Mitsuba renders are bit-identical
only single-threaded, and one-thread workers use the cores just as well); with
``scheduler="tcp://HOST:PORT"`` an existing cluster (for example one started by
dask-jobqueue on Slurm). Workers write each sample's files straight into the
output folder, so on a cluster ``--out`` must be on a filesystem they share.

Finished samples (``record.json`` present) are skipped on a rerun; a sample that
raises is recorded in ``failed.json`` and the others go on.
"""

from __future__ import annotations

import dataclasses
import os
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.config.provenance import input_file_digests, provenance
from landsight.studies.config.study import StudyConfig
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.sweep import Sample, Sweep, expand_sweep
from landsight.studies.products.store import (
    FAILED_FILE,
    RECORD_FILE,
    StudyLock,
    StudyStore,
    atomic_write_json,
    files_written,
)


@dataclass(frozen=True)
class RunSummary:
    """What a run did."""

    out_dir: Path
    total: int
    done: int
    skipped: int
    failed: int
    seconds: float
    failures: list = field(default_factory=list)
    #: Whether another study's files were deleted first (``replace``).
    removed_other_study: bool = False


def _limit_library_threads(threads: int) -> None:
    """Keep OpenCV's and OpenEXR's thread pools within the sample's thread budget, so
    that one-thread Dask workers sharing a machine do not oversubscribe its cores."""
    import cv2
    import OpenEXR

    cv2.setNumThreads(int(threads))
    OpenEXR.set_global_thread_count(int(threads) if threads > 1 else 0)


def execute_sample(sample_doc: dict, out_dir: str, variant: str | None = None,
                   threads: int = 1, study_hash: str | None = None) -> dict:
    """:func:`_execute_sample` with the library's Python warnings caught and returned.

    A Dask worker prints a warning itself, with its source line and whatever ``-q`` said;
    returned as ``"warnings"`` (their distinct messages), the caller logs them, one line
    each, at the verbosity of the command.
    """
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        res = _execute_sample(sample_doc, out_dir, variant, threads, study_hash)
    if caught:
        res["warnings"] = list(dict.fromkeys(str(w.message) for w in caught))
    return res


def _log_warnings(res: dict, seen: set) -> None:
    """Log a sample's warnings (:func:`execute_sample`), each distinct message once."""
    import logging

    for message in res.get("warnings", ()):
        if message not in seen:
            seen.add(message)
            logging.getLogger("landsight.run").warning(
                "%s (sample %s)", message.removeprefix("landsight: "), res.get("sample_id"))


def _execute_sample(sample_doc: dict, out_dir: str, variant: str | None = None,
                    threads: int = 1, study_hash: str | None = None) -> dict:
    """Run one sample in this process and write its files; never raises for sample errors.

    ``record.json`` (or ``failed.json``) carries the study's ``config_hash`` (so that a
    sample copied in from another study is recognised) and ``files``, every file of the
    sample folder (what ``--replace`` may delete).

    Returns
    -------
    dict
        ``{"sample_id", "status": "done"|"skipped"|"failed", "seconds", "error"?}``
    """
    from landsight.renderers.backend import set_variant
    from landsight.studies.experiment.pipeline import run_sample, sample_seed

    sample = Sample.model_validate(sample_doc)
    store = StudyStore(out_dir)
    sid = sample.sample_id
    sdir = store.sample_dir(sid)
    if store.is_finished(sid):
        return {"sample_id": sid, "status": "skipped", "seconds": 0.0}
    sdir.mkdir(parents=True, exist_ok=True)
    for stale in sdir.rglob(".*.tmp*"):  # writes a killed run left half-done
        stale.unlink(missing_ok=True)
    t0 = time.perf_counter()
    try:
        used_variant = set_variant(variant, threads=threads)
        _limit_library_threads(threads)
        record = run_sample(sample, sdir)
        seconds = time.perf_counter() - t0
        record = {"sample_id": sid, "index": sample.index, "config_hash": study_hash,
                  "folder": str(sdir.relative_to(store.root)), "overrides": sample.overrides,
                  "config": sample.config.model_dump(mode="json"), "seconds": seconds,
                  **provenance(used_variant), **record,
                  "files": sorted({*files_written(sdir), RECORD_FILE})}
        atomic_write_json(sdir / RECORD_FILE, record)
        (sdir / FAILED_FILE).unlink(missing_ok=True)
        return {"sample_id": sid, "status": "done", "seconds": seconds}
    except Exception as exc:  # a failed sample must not stop the study
        seconds = time.perf_counter() - t0
        atomic_write_json(sdir / FAILED_FILE, {
            "sample_id": sid, "config_hash": study_hash, "overrides": sample.overrides,
            "files": sorted({*files_written(sdir), FAILED_FILE}),
            "seed": sample_seed(sample.config.seed, sample.overrides),
            "replicate": sample.replicate, "config": sample.config.model_dump(mode="json"),
            "error": f"{type(exc).__name__}: "
            f"{exc}", "traceback": traceback.format_exc(), "seconds": seconds})
        return {"sample_id": sid, "status": "failed", "seconds": seconds,
                "error": f"{type(exc).__name__}: {exc}"}


#: Tasks held by the scheduler per worker (a running one and a few queued), at least
#: ``MIN_IN_FLIGHT`` in all.
TASKS_PER_WORKER = 4
MIN_IN_FLIGHT = 8


def study_document(study: StudyConfig, samples: Sweep) -> dict:
    """``study.json``: the config, its hash, the SHA-256 of every rule, certainty and
    lander file it reads (``input_files``, part of the hash) and the sample list."""
    return {"name": study.name, "config_hash": study.hash(), "schema_version":
            study.schema_version, "config": study.model_dump(mode="json"),
            "input_files": input_file_digests(study),
            "samples": [{"sample_id": samples.sample_id(i), "index": i,
                         "overrides": samples.overrides(i)} for i in range(len(samples))],
            **provenance()}


def prepare(study: StudyConfig, out_dir: str | os.PathLike) -> tuple[StudyStore, Sweep]:
    """Validate, expand and bind the output folder; raises InputError before writing.
    Call it holding the folder's :class:`landsight.studies.products.store.StudyLock`."""
    samples = expand_sweep(study)
    store = StudyStore(out_dir)
    store.check_compatible(study.hash())
    store.initialise(study_document(study, samples))
    return store, samples


@contextmanager
def locked_folder(study: StudyConfig, out_dir: str | os.PathLike, wait: bool = False,
                  replace: bool = False):
    """Hold ``out_dir`` for one run: validate the sweep, take the folder's lock (a live
    run's lock refuses, ``--replace`` or not; a stale one is taken over), then, with
    ``replace``, delete another study's files
    (:meth:`landsight.studies.products.store.StudyStore.remove_other_study`). Yields the store and
    whether another study was removed. A folder this call created is removed again when
    the run is refused before it writes anything of its own.
    """
    expand_sweep(study)  # bad input refused before the folder exists
    root = Path(out_dir)
    if root.exists() and not root.is_dir():
        raise InputError("--out", f"{root} exists and is not a folder")
    store = StudyStore(root)
    if not replace:
        store.check_compatible(study.hash())  # refused before a lock is written into it
    created = not root.exists()
    root.mkdir(parents=True, exist_ok=True)
    try:
        # --replace never waits for a live run: the folder it would delete is in use
        with StudyLock(root, wait=wait and not replace, replacing=replace):
            removed = store.remove_other_study(study.hash()) if replace else False
            yield store, removed
    finally:
        if created and root.is_dir() and not any(root.iterdir()):
            root.rmdir()

def _make_client(scheduler: str | None, workers: int | None, n_tasks: int):
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise InputError("--scheduler", f"cannot reach Dask scheduler {scheduler} "
                                            f"({exc})") from None
    n = workers or os.cpu_count() or 1
    n = max(1, min(n, n_tasks))
    with local_worker_environment():
        # ":0": the dashboard on a free port; None still tried 8787 and, where it was
        # taken, Dask warned "Port 8787 is already in use" into the user's terminal
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


def local_worker_environment():
    """Dask configuration for the worker processes of a LocalCluster started here.

    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which makes glibc
    hand memory back to the system at almost every free and - by fixing the thresholds -
    serve every allocation above 128 kB with a fresh ``mmap``. A sample allocates and
    frees many camera-sized arrays, and paying their page faults again and again made
    the numpy stages of a sample 2-3 times slower in a worker than in a plain process.
    Unsetting it gives the workers glibc's own adaptive thresholds, like any process.
    (Clusters given by ``--scheduler`` keep their own configuration.)
    """
    import dask

    return dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None})


def run_study(study: StudyConfig | str | os.PathLike, out_dir: str | os.PathLike,
              scheduler: str | None = None,
              workers: int | None = None, progress: bool = True,
              variant: str | None = None, wait: bool = False,
              replace: bool = False) -> RunSummary:
    """Run every unfinished sample of ``study`` into ``out_dir`` and write the manifest.

    Parameters
    ----------
    study : StudyConfig or path
        The study, or its TOML file (:func:`landsight.studies.config.study_file.load_study`).
    scheduler : str, optional
        Address of an existing Dask scheduler; default: a LocalCluster.
    workers : int, optional
        LocalCluster worker processes (default: the number of cores).
    variant : str, optional
        Mitsuba variant for the workers (default: automatic, see renderers.backend).
    wait : bool
        Wait for another run on the same folder to finish instead of refusing
        (:class:`landsight.studies.products.store.StudyLock`).
    replace : bool
        Delete another study's files from ``out_dir`` first (:func:`locked_folder`).
    """
    t0 = time.perf_counter()
    if not isinstance(study, StudyConfig):
        study = load_study(study)
    client = cluster = None
    if scheduler:
        # unreachable: refused before --out is created, locked or cleared (--replace)
        client, cluster = _make_client(scheduler, workers, 1)
    try:
        with locked_folder(study, out_dir, wait=wait, replace=replace) as (store, removed):
            store, samples = prepare(study, out_dir)
            pending = [i for i in range(len(samples))
                       if not store.is_finished(samples.sample_id(i))]
            if pending and client is None:
                client, cluster = _make_client(None, workers, len(pending))
            summary = _run_locked(study, store, samples, pending, client, progress, variant,
                                  t0)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return dataclasses.replace(summary, removed_other_study=removed)


def _run_locked(study, store, samples, pending, client, progress, variant, t0) -> RunSummary:
    from distributed import as_completed
    from tqdm import tqdm

    from landsight.studies.products.manifest import write_dataset_docs, write_manifest

    skipped = len(samples) - len(pending)
    done = failed = 0
    failures = []
    bar = tqdm(total=len(samples), initial=skipped, desc=f"study {study.name}", unit="sample",
               disable=not progress, dynamic_ncols=True)
    bar.set_postfix(done=skipped, failed=0, remaining=len(pending))
    if pending:
        try:
            # bounded batches: the scheduler holds a few tasks per worker, never millions
            n_workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
            in_flight = max(MIN_IN_FLIGHT, TASKS_PER_WORKER * n_workers)
            queue = iter(pending)
            futures: dict = {}
            study_hash = study.hash()  # reads the rule files: once, not per sample
            seen: set = set()

            def submit_next(ac=None) -> bool:
                i = next(queue, None)
                if i is None:
                    return False
                s = samples[i]  # built and validated when it is submitted
                fut = client.submit(execute_sample, s.model_dump(mode="json"), str(store.root),
                                    variant, 1, study_hash,
                                    key=f"landsight-{study_hash}-{s.sample_id}", pure=False)
                futures[fut] = s.sample_id
                if ac is not None:
                    ac.add(fut)
                return True

            for _ in range(in_flight):
                if not submit_next():
                    break
            ac = as_completed(list(futures))
            for fut in ac:
                try:
                    res = fut.result()
                except Exception as exc:  # worker died: the sample is failed, not the study
                    res = {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                           "sample_id": futures[fut]}
                futures.pop(fut, None)
                _log_warnings(res, seen)
                if res["status"] == "failed":
                    failed += 1
                    failures.append(res)
                else:
                    done += 1
                bar.update(1)
                bar.set_postfix(done=skipped + done, failed=failed,
                                remaining=len(pending) - done - failed)
                submit_next(ac)
        finally:
            for fut in futures:  # interrupted: nothing left running on the cluster
                fut.cancel()
    bar.close()
    write_manifest(store)
    write_dataset_docs(store)
    return RunSummary(out_dir=store.root, total=len(samples), done=done, skipped=skipped,
                      failed=failed, seconds=time.perf_counter() - t0, failures=failures)


def run_study_inline(study: StudyConfig, out_dir: str | os.PathLike, threads: int | None = None,
                     variant: str | None = None) -> RunSummary:
    """The same samples in a plain in-process loop (no Dask): the benchmark's baseline."""
    t0 = time.perf_counter()
    with locked_folder(study, out_dir):
        store, samples = prepare(study, out_dir)
        return _inline_locked(store, samples, threads, variant, t0, study.hash())


def _inline_locked(store, samples, threads, variant, t0, study_hash) -> RunSummary:
    from landsight.studies.products.manifest import write_dataset_docs, write_manifest

    done = skipped = failed = 0
    failures = []
    seen: set = set()
    for s in samples:
        res = execute_sample(s.model_dump(mode="json"), str(store.root), variant,
                             threads or os.cpu_count() or 1, study_hash)
        _log_warnings(res, seen)
        if res["status"] == "done":
            done += 1
        elif res["status"] == "skipped":
            skipped += 1
        else:
            failed += 1
            failures.append(res)
    write_manifest(store)
    write_dataset_docs(store)
    return RunSummary(out_dir=store.root, total=len(samples), done=done, skipped=skipped,
                      failed=failed, seconds=time.perf_counter() - t0, failures=failures)
