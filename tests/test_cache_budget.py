"""Bounded on-disk caches: the program store, JAX's persistent cache and ``prahv cache``.

The eviction logic runs on fake entries (files of the right names and sizes, their recency set
with ``os.utime``); one small real `ProgramCache` round trip checks the store's own writes and
reads. Every test works in a temporary folder (a folder argument or ``$PRAHV_CACHE_DIR``).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from prahv_jax import _disk_budget
from prahv_jax._disk_budget import check_budget, evict_least_recent, scan_entries
from prahv_jax._errors import PrahvInputError
from prahv_jax._trajectory._program_store import (
    entry_key,
    program_store_usage,
    prune_program_store,
    read_entry,
    write_entry,
)
from prahv_jax._trajectory._xla_cache import bound_xla_cache, prune_cache_folder, prune_xla_cache, xla_entry_key
from prahv_jax.cli import main

MACHINE = "58d4df91193448b6"
NOW = time.time()


def _key(i: int) -> str:
    return f"{i:064x}"


def _file(path: Path, size: int, age: float) -> Path:
    """A file of `size` bytes last modified (and accessed) `age` seconds ago."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\0" * size)
    os.utime(path, (NOW - age, NOW - age))
    return path


def _program(store: Path, i: int, *, size: int = 1000, age: float = 0.0, exported: bool = True) -> list[Path]:
    """A fake program entry: its executable (``size`` bytes) and its exported program (``size // 4``)."""
    files = [_file(store / f"{_key(i)}-{MACHINE}.xlaexe", size, age)]
    if exported:
        files.append(_file(store / f"{_key(i)}.jaxexport", size // 4, age))
    return files


def _keys(store: Path) -> set[str]:
    return {e.key for e in scan_entries(store, entry_key)}


def test_least_recently_used_programs_go_first_with_both_files(tmp_path):
    store = tmp_path / "prahv_programs"
    for i, age in enumerate([50.0, 10.0, 40.0, 20.0, 30.0]):  # key 0 oldest, then 2, 4, 3, 1
        _program(store, i, age=age)
    # 1250 bytes per key; a budget of three keys removes the two least recently used, 0 then 2
    removed = prune_program_store(store, max_bytes=3 * 1250)
    assert removed == {"entries": 2, "files": 4, "bytes": 2500}
    assert _keys(store) == {_key(1), _key(3), _key(4)}
    assert not list(store.glob(f"{_key(0)}*")) and not list(store.glob(f"{_key(2)}*"))  # the pair together
    assert sum(e.size for e in scan_entries(store, entry_key)) <= 3 * 1250
    # every executable of a key counts and goes with it (two machines)
    _file(store / f"{_key(1)}-ffffffffffffffff.xlaexe", 1000, 60.0)  # older file, but key 1 was used 10 s ago
    prune_program_store(store, max_bytes=2 * 1250)  # 2250 + 1250 + 1250 bytes: keys 4 and 3 go
    assert _keys(store) == {_key(1)} and len(list(store.glob(f"{_key(1)}-*.xlaexe"))) == 2


def test_written_entry_survives_a_budget_smaller_than_itself(tmp_path):
    store = tmp_path / "prahv_programs"
    for i in range(3):
        _program(store, i, age=100.0 - i)
    new = store / f"{_key(7)}-{MACHINE}.xlaexe"
    write_entry(new, b"x" * 5000, max_bytes=10)  # the new entry alone is over the budget
    assert new.read_bytes() == b"x" * 5000
    assert _keys(store) == {_key(7)}
    # its exported program written next: the key is kept whole
    write_entry(store / f"{_key(7)}.jaxexport", b"y" * 100, max_bytes=10)
    assert sorted(p.name for p in store.iterdir()) == [f"{_key(7)}-{MACHINE}.xlaexe", f"{_key(7)}.jaxexport"]


def test_reading_an_entry_marks_it_used(tmp_path):
    store = tmp_path / "prahv_programs"
    a, b = _program(store, 0, age=100.0, exported=False)[0], _program(store, 1, age=50.0, exported=False)[0]
    assert read_entry(a) == b"\0" * 1000
    assert abs(a.stat().st_mtime - time.time()) < 5.0  # a read alone sets no mtime: read_entry does
    prune_program_store(store, max_bytes=1000)
    assert a.exists() and not b.exists()  # b is now the least recently used
    assert read_entry(store / "missing.xlaexe") is None


def test_concurrent_deletion_is_skipped(tmp_path, monkeypatch):
    store = tmp_path / "prahv_programs"
    for i in range(6):
        _program(store, i, age=60.0 - i)
    real_scandir = os.scandir

    def scandir_then_another_process_removes(folder):
        listing = list(real_scandir(folder))
        for item in listing[::2]:  # after the listing, before the stat
            os.unlink(item.path)
        return iter(listing)

    monkeypatch.setattr(_disk_budget.os, "scandir", scandir_then_another_process_removes)
    entries = scan_entries(store, entry_key)
    monkeypatch.undo()
    assert entries and all(os.path.exists(f) for e in entries for f in e.files)
    for f in list(store.iterdir())[::2]:  # and again between the scan and the eviction
        f.unlink()
    evict_least_recent(scan_entries(store, entry_key), 0)
    for e in entries:
        for f in e.files:
            Path(f).unlink(missing_ok=True)
    assert evict_least_recent(entries, 0)  # every file already gone: nothing raises
    assert prune_program_store(store, max_bytes=0)["files"] == 0


def test_writers_readers_and_pruners_at_once_never_raise(tmp_path):
    # threads race on the same files as processes do (unlink, stat, rename, read)
    import threading

    store = tmp_path / "prahv_programs"
    errors, stop = [], threading.Event()

    def guarded(fn):
        def loop():
            try:
                while not stop.is_set():
                    fn()
            except Exception as exc:  # noqa: BLE001 - any exception is the failure this test looks for
                errors.append(exc)
        return threading.Thread(target=loop)

    counter = iter(range(10**6))
    rng = np.random.default_rng(0)

    def write():
        i = next(counter) % 40
        write_entry(store / f"{_key(i)}-{MACHINE}.xlaexe", b"x" * 500, max_bytes=2000)
        write_entry(store / f"{_key(i)}.jaxexport", b"y" * 100, max_bytes=2000)

    def read():
        i = int(rng.integers(40))
        read_entry(store / f"{_key(i)}-{MACHINE}.xlaexe")
        read_entry(store / f"{_key(i)}.jaxexport")

    threads = [guarded(write), guarded(read), guarded(lambda: prune_program_store(store, max_bytes=0))]
    for t in threads:
        t.start()
    time.sleep(1.0)
    stop.set()
    for t in threads:
        t.join()
    assert not errors, errors
    assert next(counter) > 10  # the writer did write
    prune_program_store(store, max_bytes=2000)
    assert sum(e.size for e in scan_entries(store, entry_key)) <= 2000


def test_hints_pruned_with_their_keys_and_stale_temporaries(tmp_path):
    store = tmp_path / "prahv_programs"
    _program(store, 0, age=100.0)
    _program(store, 1, age=1.0)
    hints = store / "hints"
    for name, text in (("a.json", [_key(0)]), ("b.json", [_key(0), _key(1)]), ("c.json", "not json")):
        (hints / name).parent.mkdir(parents=True, exist_ok=True)
        (hints / name).write_text(text if isinstance(text, str) else json.dumps(text))
        os.utime(hints / name, (NOW - 10.0, NOW - 10.0))
    (hints / "d.json").write_text(json.dumps([_key(0)]))  # written just now, perhaps for a key the prune did not see
    fresh = _file(hints / ".b.json.x1.tmp.json", 10, 1.0)  # another process's write in progress
    stale = _file(store / f".{_key(2)}.jaxexport.x2.tmp.jaxexport", 10, 7200.0)  # an interrupted write
    prune_program_store(store, max_bytes=1250)  # key 0 goes
    assert sorted(p.name for p in hints.iterdir()) == [".b.json.x1.tmp.json", "b.json", "d.json"]
    assert fresh.exists() and not stale.exists()
    assert program_store_usage(store)["hints"] == 2


def _xla(folder: Path, name: str, *, size: int, age: float, atime_age: float | None = None, stamp: bool = False) -> None:
    f = _file(folder / f"{name}-cache", size, age)
    if atime_age is not None:  # read since it was written (atime), or JAX's own -atime stamp
        os.utime(f, (NOW - atime_age, NOW - age))
    if stamp:
        _file(folder / f"{name}-atime", 8, age)


def test_xla_cache_pruned_least_recently_used_by_mtime_or_atime(tmp_path):
    _xla(tmp_path, "jit_a-01", size=1000, age=300.0)
    _xla(tmp_path, "jit_b-02", size=1000, age=200.0, atime_age=1.0)  # old, but read a second ago
    _xla(tmp_path, "jit_c-03", size=1000, age=100.0, stamp=True)
    _file(tmp_path / ".lockfile", 0, 1000.0)
    _program(tmp_path / "prahv_programs", 0, age=1000.0)  # the program store beside it is not JAX's
    assert xla_entry_key("jit_c-03-atime") == "jit_c-03"
    removed = prune_xla_cache(tmp_path, max_bytes=2008)
    assert removed == {"entries": 1, "files": 1, "bytes": 1000}
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lockfile", "jit_b-02-cache", "jit_c-03-atime", "jit_c-03-cache",
                                                           "prahv_programs"]
    assert bound_xla_cache(tmp_path, max_bytes=1000) == {"entries": 1, "files": 2, "bytes": 1008}  # c, then due again in an hour
    assert bound_xla_cache(tmp_path, max_bytes=5000) is None  # not due: pruned within the hour to less
    assert bound_xla_cache(tmp_path, max_bytes=0)["entries"] == 1  # a smaller budget than the last prunes at once
    _xla(tmp_path, "jit_d-04", size=1000, age=0.0)
    assert bound_xla_cache(tmp_path, max_bytes=0) is None and bound_xla_cache(tmp_path, max_bytes=0, interval=0.0)["entries"] == 1
    assert (tmp_path / "prahv_programs").is_dir() and len(list((tmp_path / "prahv_programs").iterdir())) == 2


def test_one_budget_for_programs_and_xla_together(tmp_path):
    _program(tmp_path / "prahv_programs", 0, age=300.0)  # 1250 bytes
    _xla(tmp_path, "jit_a-01", size=1000, age=200.0)
    _program(tmp_path / "prahv_programs", 1, age=100.0)
    _xla(tmp_path, "jit_b-02", size=1000, age=50.0)
    removed = prune_cache_folder(tmp_path, max_bytes=2300)  # program 0 and jit_a go: the oldest of both
    assert removed["programs"]["entries"] == 1 and removed["xla"]["entries"] == 1
    assert _keys(tmp_path / "prahv_programs") == {_key(1)} and (tmp_path / "jit_b-02-cache").exists()


def test_enable_compilation_cache_prunes_and_sets_only_the_cache_config(tmp_path, monkeypatch):
    import jax

    from prahv_jax._trajectory._compile_cache import enable_compilation_cache

    for i in range(4):
        _xla(tmp_path, f"jit_f-{i:02d}", size=1000, age=100.0 - i)
    updates = {}
    monkeypatch.setattr(jax.config, "update", lambda name, value: updates.__setitem__(name, value))  # no global change
    assert enable_compilation_cache(str(tmp_path), max_bytes=2000) == str(tmp_path)
    assert sorted(p.name for p in tmp_path.glob("*-cache")) == ["jit_f-02-cache", "jit_f-03-cache"]
    assert updates["jax_compilation_cache_dir"] == str(tmp_path)
    with pytest.raises(PrahvInputError, match="max_bytes"):
        enable_compilation_cache(str(tmp_path), max_bytes=-1)


def test_budget_validation():
    assert check_budget("b", np.int64(5)) == 5
    for bad in (-1, 1.5, "10", True, None):
        with pytest.raises(PrahvInputError, match="b must be"):
            check_budget("b", bad)


def test_program_cache_round_trip_keeps_the_store_within_budget(tmp_path):
    import jax.numpy as jnp

    from prahv_jax._trajectory._compile_cache import ProgramCache

    def run(x):
        return {"y": jnp.sin(x) * 2.0}

    x3, x4 = np.linspace(0.0, 1.0, 3), np.linspace(0.0, 1.0, 4)
    with pytest.raises(PrahvInputError, match="max_disk_bytes"):
        ProgramCache(tmp_path, max_disk_bytes=-5)
    programs = ProgramCache(tmp_path, tiered=False, max_disk_bytes=0)
    np.testing.assert_allclose(programs.compiled(run, ("budget-test",), None, (x3,))(x3)["y"], 2 * np.sin(x3), rtol=1e-6)
    store = tmp_path / "prahv_programs"
    first = _keys(store)
    assert len(first) == 1 and len(list(store.iterdir())) == 2  # executable and exported program of one key
    np.testing.assert_allclose(programs.compiled(run, ("budget-test",), None, (x4,))(x4)["y"], 2 * np.sin(x4), rtol=1e-6)
    second = _keys(store)
    assert len(second) == 1 and second != first  # budget 0: only the key just written is left
    exe = next(store.glob("*.xlaexe"))
    os.utime(exe, (NOW - 1000.0, NOW - 1000.0))
    again = ProgramCache(tmp_path, tiered=False)  # a fresh process's cache: loads it from disk
    np.testing.assert_allclose(again.compiled(run, ("budget-test",), None, (x4,))(x4)["y"], 2 * np.sin(x4), rtol=1e-6)
    assert time.time() - exe.stat().st_mtime < 60.0  # the load marked it used


def _cli(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_info_clear_prune(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path))
    jax_folder = tmp_path / "jax"
    _program(jax_folder / "prahv_programs", 0, age=300.0)
    _program(jax_folder / "prahv_programs", 1, age=10.0)
    _xla(jax_folder, "jit_a-01", size=1000, age=200.0, stamp=True)
    _file(tmp_path / "fit-paper-0123.json", 300, 0.0)
    _file(tmp_path / "notes.txt", 50, 0.0)  # not a cache file: never counted nor removed
    rc, out, _ = _cli(capsys, "cache", "info", "--json")
    assert rc == 0
    info = json.loads(out)
    assert info["root"] == str(tmp_path)
    assert (info["programs"]["entries"], info["programs"]["executables"], info["programs"]["bytes"]) == (2, 2, 2500)
    assert (info["xla"]["entries"], info["xla"]["files"], info["xla"]["bytes"]) == (1, 2, 1008)
    assert (info["other"]["files"], info["other"]["bytes"], info["other"]["max_bytes"]) == (1, 300, 128 * 2**20)
    assert info["total_bytes"] == 2500 + 1008 + 300 and info["programs"]["max_bytes"] == 512 * 2**20

    rc, out, _ = _cli(capsys, "cache", "prune", "--max-bytes", "2K", "--json")
    pruned = json.loads(out)
    assert rc == 0 and pruned["max_bytes"] == 2048
    assert pruned["removed"]["programs"]["entries"] == 1 and pruned["removed"]["xla"]["entries"] == 1
    assert pruned["remaining_bytes"] == 1250 and _keys(jax_folder / "prahv_programs") == {_key(1)}

    rc, out, _ = _cli(capsys, "cache", "clear", "--programs", "--json")
    cleared = json.loads(out)
    assert rc == 0 and cleared["removed"] == {"programs": {"entries": 1, "files": 2, "bytes": 1250}}
    rc, out, _ = _cli(capsys, "cache", "clear")
    assert rc == 0 and "removed_bytes: 300" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jax", "notes.txt"]


def test_cli_info_of_a_cache_never_written(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path / "none"))
    rc, out, _ = _cli(capsys, "cache", "info", "--json")
    info = json.loads(out)
    assert rc == 0 and info["exists"] is False and info["total_bytes"] == 0 and info["programs"]["entries"] == 0
    rc, out, _ = _cli(capsys, "cache", "prune", "--json")
    assert rc == 0 and json.loads(out)["removed_bytes"] == 0 and not (tmp_path / "none").exists()  # creates nothing


@pytest.mark.parametrize("argv, msg", [
    (("cache",), "required"),
    (("cache", "clear", "--everything"), "unrecognized"),
    (("cache", "prune", "--max-bytes", "lots"), "size in bytes"),
    (("cache", "prune", "--max-bytes", "-3"), "--max-bytes"),
    (("cache", "sweep"), "invalid choice"),
])
def test_cli_bad_input_exits_2(tmp_path, monkeypatch, capsys, argv, msg):
    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path))
    rc, out, err = _cli(capsys, *argv)
    assert rc == 2 and msg in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cached_results_are_kept_within_their_budget(tmp_path):
    """`bound_result_cache`: the fits, tables and plans of the cache root, least recently used first,
    never the file just written; temporaries, foreign files and the ``jax`` folder are not entries."""
    from prahv_jax._result_cache import bound_result_cache

    _file(tmp_path / "fit-paper-old.json", 100, 400.0)
    _file(tmp_path / "six-dof-tables-old.nc", 100, 300.0)
    _file(tmp_path / "six-dof-fit-used.json", 100, 1.0)  # old but just read: touched
    written = _file(tmp_path / "plan-new.json", 100, 500.0)  # counts, never removed
    _file(tmp_path / "notes.txt", 10_000, 600.0)
    _file(tmp_path / ".fit-paper-x.json.tmp1", 10_000, 600.0)
    _xla(tmp_path / "jax", "jit_a-01", size=10_000, age=600.0, stamp=False)
    removed = bound_result_cache(written, max_bytes=250)
    assert [e.key for e in removed] == ["fit-paper-old.json", "six-dof-tables-old.nc"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".fit-paper-x.json.tmp1", "jax", "notes.txt",
                                                          "plan-new.json", "six-dof-fit-used.json"]
    assert bound_result_cache(written, max_bytes=0) and sorted(p.name for p in tmp_path.glob("*.json")) == ["plan-new.json"]
    with pytest.raises(PrahvInputError, match="max_bytes"):
        bound_result_cache(written, max_bytes=-1)
