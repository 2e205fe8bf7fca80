"""The run executor: content-hash cache, resume after a kill, Dask LocalCluster == in-process."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.effects import unregister_effect
from aerowarp.effects.base import load_plugin
from aerowarp.fit.cache import SIMULATED_BY, RunCache, canonical_json, code_digest, run_key
from aerowarp.fit.executor import Executor, Job, RunsFailed, check_scheduler_address
from aerowarp.fit.tasks import simulation_job
from aerowarp.scene import load_scene


def cheap_task(payload: dict) -> dict:
    """A picklable stand-in for a simulation: a noisy linear-elastic curve, E = kn / (4 R) (Eq. 1)."""
    time.sleep(payload.get("sleep_s", 0.0))
    if payload.get("fail"):
        raise RuntimeError("this run was asked to fail")
    rng = np.random.default_rng(payload["seed"])
    strain = np.linspace(0.0, 0.8, 41)
    modulus = payload["kn"] / (4.0 * payload["radius_m"])
    stress = modulus * strain * (1.0 + 0.01 * rng.standard_normal(strain.size))
    return {"summary": {"modulus_pa": float(np.polyfit(strain[:5], stress[:5], 1)[0])},
            "curve": {"strain": strain.tolist(), "stress_pa": stress.tolist()}}


def make_jobs(n: int, sleep_s: float = 0.0, seed: int = 1) -> list[Job]:
    jobs = []
    for k in range(n):
        payload = {"kn": 50.0 + 10.0 * k, "radius_m": 3.5e-8, "seed": seed, "sleep_s": sleep_s}
        params = {key: v for key, v in payload.items() if key != "sleep_s"}
        jobs.append(Job(run_key("cheap_task", params, seed), payload, label=f"kn={payload['kn']}"))
    return jobs


def test_the_code_digest_changes_with_any_simulation_source_file(tmp_path):
    """A refactor of a kernel (even one meant to be byte-identical) gives new run keys: cached runs made before it
    are not reused."""
    (tmp_path / "dem").mkdir()
    (tmp_path / "dem" / "kernels.py").write_text("x = 1\n")
    (tmp_path / "scene.py").write_text("y = 2\n")
    before = code_digest(tmp_path, ("dem", "scene.py"))
    assert code_digest(tmp_path, ("dem", "scene.py")) == before
    (tmp_path / "dem" / "kernels.py").write_text("x = 1.0\n")
    assert code_digest(tmp_path, ("dem", "scene.py")) != before
    (tmp_path / "dem" / "kernels.py").write_text("x = 1\n")
    (tmp_path / "dem" / "walls.py").write_text("")
    assert code_digest(tmp_path, ("dem", "scene.py")) != before


PACKAGE = Path(__file__).resolve().parents[1] / "aerowarp"

DECIDE_NOTHING_OF_A_RUN = {
    "errors.py": "the InputError messages",
    "outputs.py": "writing files without overwriting",
    "result.py": "the Result container, filled in api.py",
    "fit/__init__.py": "the package's docstring",
    "fit/cache.py": "the keys and the cache's files",
    "fit/executor.py": "where and in what order runs go",
    "fit/params.py": "the [sweep] section, which takes no part in a run (tasks.NOT_SIMULATED)",
}
"""Modules a run imports that are left out of the code digest, and why each cannot change a run's result."""


def imported_modules(entry: Path) -> set[str]:
    """Paths (under aerowarp/) of the package's modules that ``entry`` imports, directly or through others, and the
    ``__init__`` of each package on the way: a static reading of the import statements (at any depth of the code)."""
    import ast

    def module_file(parts: list[str]) -> Path | None:
        path = PACKAGE.parent.joinpath(*parts)
        return next((f for f in (path / "__init__.py", path.with_suffix(".py")) if f.is_file()), None)

    seen, todo = set(), [entry]
    while todo:
        source = todo.pop()
        if source in seen:
            continue
        seen.add(source)
        package = list(source.relative_to(PACKAGE.parent).parts[:-1])
        for node in ast.walk(ast.parse(source.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = package[:len(package) - node.level + 1] if node.level else []
                module = base + (node.module.split(".") if node.module else [])
                names = [module] + [module + [alias.name] for alias in node.names]
            elif isinstance(node, ast.Import):
                names = [alias.name.split(".") for alias in node.names]
            else:
                continue
            for parts in names:
                if parts[:1] == ["aerowarp"]:
                    todo += [f for f in (module_file(parts[:i]) for i in range(2, len(parts) + 1)) if f]
    return {f.relative_to(PACKAGE).as_posix() for f in seen}


def test_every_module_a_run_imports_is_in_the_code_digest_or_decides_nothing_of_a_run():
    """SIMULATED_BY is kept by hand: a module that a run's task reaches and that neither it covers nor
    DECIDE_NOTHING_OF_A_RUN names would let a change of it answer new runs from the cache."""
    def covered(module: str) -> bool:
        return any(module == part or module.startswith(part + "/") for part in SIMULATED_BY)

    reached = imported_modules(PACKAGE / "fit" / "tasks.py")
    assert {"dem/kernels.py", "api.py", "effects/apply.py"} <= reached          # the reading follows the imports
    assert sorted(m for m in reached if not covered(m) and m not in DECIDE_NOTHING_OF_A_RUN) == []
    assert sorted(set(DECIDE_NOTHING_OF_A_RUN) - reached) == []                 # no stale exemption


PLUGIN_SOURCE = textwrap.dedent("""
    import dataclasses
    from aerowarp.config import param
    from aerowarp.effects import Effect, register_effect
    from aerowarp.effects.base import set_material

    @dataclasses.dataclass(frozen=True)
    class StiffeningParams:
        stiffening: float = param(0.0, unit="1", doc="fractional bond stiffening", ge=0.0, le=5.0)

    def apply_stiffening(material, protocol, structure, params):
        scale = material.bond_stiffness_scale * (1.0 + FACTOR * params.stiffening)
        return set_material(material, "effects.test_cached_stiffening", bond_stiffness_scale=scale), structure

    register_effect(Effect(name="test_cached_stiffening", meaning="bonds stiffen", params=StiffeningParams,
                           strength="stiffening", probe=0.5, apply=apply_stiffening, laws=("bond_stiffness_scale",),
                           regimes=("elastic",), conditions="every test", shows_in=("room_temperature",)),
                    replace=True)
""")


def test_editing_a_plug_in_effect_gives_its_scenes_new_run_keys(tmp_path):
    """A plug-in's source is outside the package's digest: the key of a scene that uses the effect holds its file, so
    a run made before the user edits the plug-in is not reused; scenes without the effect keep their keys."""
    plugin = tmp_path / "my_effect.py"
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(f'base = "{(PACKAGE.parent / "scenes" / "hidden_effects_ci.toml").as_posix()}"\n'
                          "[effects.test_cached_stiffening]\nstiffening = 0.5\n")
    try:
        plugin.write_text("FACTOR = 1.0\n" + PLUGIN_SOURCE)
        load_plugin(str(plugin))
        scene = load_scene(scene_file)
        plain = load_scene(PACKAGE.parent / "scenes" / "hidden_effects_ci.toml")
        before, plain_before = simulation_job(scene).key, simulation_job(plain).key
        assert simulation_job(scene).key == before
        plugin.write_text("FACTOR = 2.0\n" + PLUGIN_SOURCE)
        assert simulation_job(scene).key != before
        assert simulation_job(plain).key == plain_before
    finally:
        unregister_effect("test_cached_stiffening")


def test_run_key_is_a_content_hash():
    params = {"material": {"kn_n_per_m": 140.0, "friction": 0.6}, "structure": {"seed": 1, "box_m": (1e-7, 1e-7)}}
    reordered = {"structure": {"box_m": [1e-7, 1e-7], "seed": 1}, "material": {"friction": 0.6, "kn_n_per_m": 140.0}}
    key = run_key("simulate", params, 1)
    assert key == run_key("simulate", reordered, 1)
    assert len(key) == 64 and int(key, 16) >= 0
    changed = {"material": {"kn_n_per_m": 140.00000000000003, "friction": 0.6}, "structure": params["structure"]}
    assert run_key("simulate", changed, 1) != key
    assert run_key("simulate", params, 2) != key
    assert run_key("simulate", params, 1, version="0.0.0") != key
    assert run_key("simulate", params, 1, code="another source") != key
    assert run_key("other", params, 1) != key
    assert canonical_json({"a": np.float64(0.1), "b": np.int64(3), "c": -0.0}) == '{"a":0.1,"b":3,"c":0.0}'


def test_cache_roundtrip_and_unreadable_entries(tmp_path):
    cache = RunCache(tmp_path)
    record = {"summary": {"modulus_pa": 1.2345678901234567e8, "nan": float("nan")}, "curve": {"strain": [0.0, 0.1]}}
    key = "ab" + "0" * 62
    assert cache.get(key) is None
    cache.put(key, record)
    back = cache.get(key)
    assert back["summary"]["modulus_pa"] == record["summary"]["modulus_pa"] and np.isnan(back["summary"]["nan"])
    assert cache.keys() == [key]
    # A truncated entry (as a crashed disk could leave) reads as missing and is rewritten by put.
    path = cache.path(key)
    path.write_text(path.read_text()[:10])
    assert cache.get(key) is None
    cache.put(key, record)
    assert cache.get(key)["curve"] == record["curve"]
    # A leftover temporary file of a killed write is not an entry.
    (path.parent / f".{key}.xyz.tmp").write_text("{")
    assert cache.keys() == [key]


def test_serial_runs_then_everything_is_cached(tmp_path):
    jobs = make_jobs(4)
    with Executor("serial", cache=RunCache(tmp_path), progress=False) as executor:
        first = executor.run(cheap_task, jobs)
        assert (executor.last_stats.executed, executor.last_stats.cached) == (4, 0)
        second = executor.run(cheap_task, jobs)
        assert (executor.last_stats.executed, executor.last_stats.cached) == (0, 4)
    assert first == second
    assert first[2]["summary"]["modulus_pa"] == pytest.approx(70.0 / (4 * 3.5e-8), rel=0.05)


def test_duplicate_jobs_run_once(tmp_path):
    jobs = make_jobs(2)
    with Executor("serial", cache=RunCache(tmp_path), progress=False) as executor:
        results = executor.run(cheap_task, jobs + jobs[:1])
        assert executor.last_stats.executed == 3 and len(RunCache(tmp_path).keys()) == 2
    assert results[0] == results[2]


def test_failed_run_keeps_the_others_and_reruns_alone(tmp_path):
    jobs = make_jobs(3)
    bad = Job(jobs[1].key, dict(jobs[1].payload, fail=True), jobs[1].label)
    cache = RunCache(tmp_path)
    with Executor("serial", cache=cache, progress=False) as executor:
        with pytest.raises(RunsFailed, match="1 of 3 runs failed; first: kn=60.0"):
            executor.run(cheap_task, [jobs[0], bad, jobs[2]])
        assert sorted(cache.keys()) == sorted([jobs[0].key, jobs[2].key])
        executor.run(cheap_task, jobs)
        assert (executor.last_stats.executed, executor.last_stats.cached) == (1, 2)


@pytest.mark.slow
def test_dask_local_cluster_matches_in_process(tmp_path):
    import cloudpickle

    # The worker processes cannot import this test module by name: send the task by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    jobs = make_jobs(6)
    with Executor("serial", cache=None, progress=False) as executor:
        serial = executor.run(cheap_task, jobs)
    with Executor("local", workers=2, cache=RunCache(tmp_path), progress=False) as executor:
        dask = executor.run(cheap_task, jobs)
        assert executor.last_stats.backend == "dask-local" and executor.last_stats.executed == 6
        pids = executor._client.run(os.getpid)
        assert len(pids) == 2 and os.getpid() not in pids.values()
    assert dask == serial


def test_killed_sweep_resumes_with_only_the_missing_runs(tmp_path):
    n = 8
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_executor import cheap_task, make_jobs
        from aerowarp.fit.cache import RunCache
        from aerowarp.fit.executor import Executor
        Executor("serial", cache=RunCache({str(tmp_path)!r}), progress=False).run(cheap_task, make_jobs({n}, sleep_s=0.4))
    """)
    process = subprocess.Popen([sys.executable, "-c", script])
    cache = RunCache(tmp_path)
    deadline = time.monotonic() + 60
    while len(cache.keys()) < 3 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    finished = len(cache.keys())
    assert 3 <= finished < n, "the sweep must be killed midway"
    with Executor("serial", cache=cache, progress=False) as executor:
        results = executor.run(cheap_task, make_jobs(n))
        assert executor.last_stats.cached == finished
        assert executor.last_stats.executed == n - finished
    with Executor("serial", cache=None, progress=False) as executor:
        assert results == executor.run(cheap_task, make_jobs(n))


def test_bad_and_unreachable_scheduler_are_input_errors(tmp_path, monkeypatch):
    with pytest.raises(InputError, match="not a Dask scheduler address"):
        check_scheduler_address("tcp://host name:99")
    with pytest.raises(InputError, match="AEROWARP_SCHEDULER"):
        monkeypatch.setenv("AEROWARP_SCHEDULER", "not an address")
        Executor()
    monkeypatch.delenv("AEROWARP_SCHEDULER")
    with pytest.raises(InputError, match="not a known executor"):
        Executor("threads")
    with socket.socket() as probe:          # a port on which nothing listens
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    cache = RunCache(tmp_path)
    jobs = make_jobs(3)
    with Executor("serial", cache=cache, progress=False) as executor:
        executor.run(cheap_task, jobs[:1])
    before = {key: cache.path(key).read_bytes() for key in cache.keys()}
    with Executor(scheduler=f"tcp://127.0.0.1:{port}", cache=cache, progress=False, connect_timeout_s=1) as executor:
        with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
            executor.run(cheap_task, jobs)
    assert {key: cache.path(key).read_bytes() for key in cache.keys()} == before
    assert json.loads(before[jobs[0].key])["key"] == jobs[0].key


@pytest.mark.slow
def test_real_sweep_on_a_dask_local_cluster_matches_in_process(tmp_path):
    from aerowarp.fit.sweep import parse_vary, run_sweep
    from aerowarp.scene import parse_scene

    scene = parse_scene({"name": "tiny", "structure": {"particles": 120, "box_m": [5e-8, 5e-8, 5e-8], "seed": 1},
                         "protocol": {"target_strain": 0.45, "log_rows": 60}}, "tiny.toml")
    varies = [parse_vary("friction=0.1,0.6", scene), parse_vary("kn=70,140", scene)]
    with Executor("serial", cache=None, progress=False) as executor:
        serial = run_sweep(scene, varies, executor)
    with Executor("local", workers=2, cache=RunCache(tmp_path), progress=False) as executor:
        dask = run_sweep(scene, varies, executor)
        assert dask.stats.backend == "dask-local" and dask.stats.executed == 4
    assert [r["curve"] for r in dask.records] == [r["curve"] for r in serial.records]
    np.testing.assert_equal(dask.runs, serial.runs)          # bit-identical, NaN where no 77 % point
