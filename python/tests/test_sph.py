"""Tests of the Python package against the command line, brute force and the
files the runs write. Run from outside `python/` (so that `import sph` finds
the installed package): `pytest python/tests`.

`sph run` is the binary in `$SPH_BIN`, or `target/release/sph` of this
checkout (built by `cargo test --release` or `cargo build --release`)."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import sph

ROOT = Path(__file__).resolve().parents[2]


def sph_bin() -> str:
    path = os.environ.get("SPH_BIN", str(ROOT / "target" / "release" / "sph"))
    assert Path(path).is_file(), f"no sph binary at {path}: build it with `cargo build --release` or set SPH_BIN"
    return path


def cli_run(out: Path, scene: str, *sets: str) -> subprocess.CompletedProcess:
    args = [sph_bin(), "run", scene, "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    return subprocess.run(args, capture_output=True, text=True)


def toml(value) -> str:
    """A Python value as `--set` takes it."""
    return json.dumps(value) if not isinstance(value, float) else repr(value)


DAM_BREAK_SETTINGS = {"end_time": 0.01, "output.interval": 0.005, "output.csv": True, "output.vtk": True,
                      "output.png": "none"}
DAM_BREAK = tuple(f"{k}={toml(v)}" for k, v in DAM_BREAK_SETTINGS.items())


def dam_break_scene() -> "sph.Scene":
    scene = sph.Scene.load("dam-break-2d")
    for key, value in DAM_BREAK_SETTINGS.items():
        scene.set(key, value)
    return scene


def test_a_python_run_has_the_bits_of_sph_run(tmp_path):
    done = cli_run(tmp_path / "cli", "dam-break-2d", *DAM_BREAK)
    assert done.returncode == 0, done.stderr
    run = sph.read_run(tmp_path / "cli")
    last = run.frames[-1].load("csv")
    sim = sph.Simulation(dam_break_scene())
    sim.run()
    assert sim.time == pytest.approx(0.01, rel=1e-12)
    assert sim.steps == run.summary["steps"]
    assert np.array_equal(last["ids"], sim.ids)
    for field in ("positions", "velocities", "densities", "pressures", "masses"):
        assert np.array_equal(last[field], getattr(sim, field)), field
    # The VTU frame holds the same values.
    vtu = run.frames[-1].load("vtu")
    assert np.array_equal(vtu["positions"][:, :2], sim.positions)
    assert np.array_equal(vtu["walls"], sim.walls)


def test_a_planted_change_breaks_the_bits(tmp_path):
    """The comparison above can fail: a velocity nudged by 1 µm/s at the start
    changes the end state."""
    sim = sph.Simulation(dam_break_scene())
    reference = sph.Simulation(dam_break_scene())
    v = sim.velocities
    fluid = np.flatnonzero(~sim.walls)
    v[fluid[0], 0] += 1e-6
    sim.velocities = v
    sim.run()
    reference.run()
    assert not np.array_equal(sim.positions, reference.positions)


def test_steps_callbacks_and_fields():
    scene = sph.Scene.load("hydrostatic-2d")
    scene.set("end_time", 0.002)
    sim = sph.Simulation(scene)
    n = len(sim)
    assert sim.positions.shape == (n, 2) and sim.velocities.shape == (n, 2)
    assert sim.ids.dtype == np.uint64 and np.all(np.diff(sim.ids.astype(np.int64)) > 0)
    assert sim.walls.dtype == bool and 0 < sim.walls.sum() < n
    times = []
    sim.run(until=0.001, callback=lambda s: times.append(s.time), every=2)
    assert times and np.all(np.diff(times) > 0) and times[-1] <= 0.001
    assert sim.time == pytest.approx(0.001, rel=1e-12)
    sim.step()
    assert sim.dt > 0 and sim.time > 0.001
    d = sim.diagnostics()
    assert d["t"] == sim.time and d["particles"] == n - sim.walls.sum()
    assert d["fluid_mass"] == pytest.approx(sim.masses[~sim.walls].sum(), rel=1e-12)
    sim.run()
    with pytest.raises(sph.SphError, match="pass a later `until`"):
        sim.step()


def test_a_self_gravitating_gas_reports_its_energies():
    scene = sph.Scene.load("evrard-3d")
    scene.set("particles.spacing", 0.2)
    sim = sph.Simulation(scene)
    d = sim.diagnostics()
    # The Evrard sphere's potential energy is -2/3 G M^2/R, less what the
    # softening and a coarse lattice take.
    assert d["potential_energy"] == pytest.approx(-2.0 / 3.0, rel=0.05)
    sim.step()
    sim.step()
    d = sim.diagnostics()
    assert d["t"] == sim.time and d["dt"] == sim.dt > 0
    assert d["kinetic_energy"] > 0 and d["thermal_energy"] > 0 and d["particles"] == len(sim)
    total = d["kinetic_energy"] + d["thermal_energy"] + d["potential_energy"]
    assert d["total_energy"] == pytest.approx(total, rel=1e-12)


def test_velocities_are_writable_for_the_fluid_only():
    scene = sph.Scene.load("hydrostatic-2d")
    sim = sph.Simulation(scene)
    v = sim.velocities
    fluid = ~sim.walls
    v[fluid] = [0.5, -0.25]
    sim.velocities = v
    assert np.all(sim.velocities[fluid] == [0.5, -0.25])
    wall = np.flatnonzero(sim.walls)[0]
    v[wall] = [1.0, 0.0]
    with pytest.raises(ValueError, match="wall"):
        sim.velocities = v
    with pytest.raises(ValueError, match="shape"):
        sim.velocities = np.zeros((3, 2))
    bad = sim.velocities
    bad[np.flatnonzero(fluid)[0], 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        sim.velocities = bad


def test_scene_errors_carry_the_messages_of_the_command_line(tmp_path):
    scene = sph.Scene.load("dam-break-2d")
    with pytest.raises(sph.SphError) as python:
        scene.set("particles.spacing", -1.0)
    done = cli_run(tmp_path / "x", "dam-break-2d", "particles.spacing=-1.0")
    assert done.returncode == 2
    assert str(python.value) in done.stderr
    with pytest.raises(sph.SphError, match="not one of the built-in scenes"):
        sph.Scene.load("no-such-scene")
    with pytest.raises(TypeError):
        scene.set("end_time", object())
    # A refused override leaves the scene as it was.
    assert scene.overrides == [] and scene.end_time == sph.Scene.load("dam-break-2d").end_time
    scene.set("solver.method", "dfsph")
    assert "dfsph" in scene.text and scene.overrides == ['solver.method="dfsph"']


def test_density_against_brute_force():
    rng = np.random.default_rng(7)
    x = rng.random((400, 2))
    h = 0.2
    for box in (None, [1.0, 1.0]):
        rho = sph.density(x, h=h, kernel="cubic", box=box, masses=np.full(400, 0.5))
        d = x[:, None, :] - x[None, :, :]
        if box is not None:
            d -= np.round(d)
        q = np.linalg.norm(d, axis=2) / h
        # The cubic spline with support h in 2D: σ = 40 / (7 π h²) with q = r/h.
        w = np.where(q < 0.5, 6 * (q**3 - q**2) + 1, np.where(q < 1, 2 * (1 - q) ** 3, 0.0)) * 40 / (7 * np.pi * h**2)
        assert np.allclose(rho, 0.5 * w.sum(axis=1), rtol=1e-12, atol=0), box


def test_neighbours_against_brute_force():
    rng = np.random.default_rng(3)
    x = rng.random((300, 3))
    for box in (None, [1.0, 1.0, 1.0]):
        offsets, indices = sph.neighbours(x, 0.15, box=box)
        d = x[:, None, :] - x[None, :, :]
        if box is not None:
            d -= np.round(d)
        near = np.linalg.norm(d, axis=2) < 0.15
        np.fill_diagonal(near, False)
        assert offsets.shape == (301,) and offsets[-1] == len(indices)
        for i in range(300):
            assert sorted(indices[offsets[i] : offsets[i + 1]]) == list(np.flatnonzero(near[i])), i


def test_bad_arrays_are_refused():
    with pytest.raises(ValueError, match="shape"):
        sph.density(np.zeros((4, 5)), h=0.1)
    with pytest.raises(ValueError, match="finite"):
        sph.neighbours(np.array([[0.0, np.inf]]), 0.1)
    with pytest.raises(sph.SphError, match="kernel"):
        sph.density(np.zeros((4, 2)), h=0.1, kernel="nope")
    with pytest.raises(ValueError, match="radius"):
        sph.neighbours(np.zeros((4, 2)), -1.0)


def test_snapshots_of_every_format_read_back_alike(tmp_path):
    sets = ("end_time=0.002", "output.interval=0.002", "output.csv=true", "output.text=true", "output.ply=true",
            "output.vtk=true", 'output.png="none"')
    done = cli_run(tmp_path / "r", "hydrostatic-2d", *sets)
    assert done.returncode == 0, done.stderr
    run = sph.read_run(tmp_path / "r")
    assert [f.index for f in run.frames] == [0, 1]
    assert run.frames[1].time == pytest.approx(0.002) and run.summary["dim"] == 2
    assert run.diagnostics["t"][-1] == pytest.approx(0.002)
    frame = run.frames[1]
    csv = frame.load("csv")
    for fmt in ("txt", "ply", "vtu"):
        other = frame.load(fmt)
        assert np.array_equal(other["positions"], csv["positions"]), fmt
        assert np.array_equal(other["densities"], csv["densities"]), fmt
    assert frame.load("ply")["walls"].sum() > 0
    with pytest.raises(sph.SphError, match="no such file"):
        sph.read_snapshot(tmp_path / "missing.csv")


def test_hdf5_frames_open_with_h5py(tmp_path):
    import h5py

    sets = ("end_time=0.002", "output.interval=0.002", "output.csv=true", "output.ply=true", "output.hdf5=true",
            'output.png="none"')
    done = cli_run(tmp_path / "r", "hydrostatic-2d", *sets)
    assert done.returncode == 0, done.stderr
    path = tmp_path / "r" / "frames" / "frame_00001.hdf5"
    csv = sph.read_snapshot(path.with_suffix(".csv"))
    fluid = ~sph.read_snapshot(tmp_path / "r" / "frames" / "frame_00001.ply")["walls"]
    with h5py.File(path, "r") as f:
        header = f["Header"].attrs
        assert header["Dimension"][0] == 2 and header["Time"][0] == pytest.approx(0.002)
        assert header["NumPart_ThisFile"][0] == fluid.sum() == f["PartType0/Coordinates"].shape[0]
        assert f["Units"].attrs["Unit length in cgs (U_L)"][0] == 100.0
        gas = f["PartType0"]
        assert np.array_equal(gas["Coordinates"][:, :2], csv["positions"][fluid])
        assert np.array_equal(gas["ParticleIDs"][...], csv["ids"][fluid])
        assert np.array_equal(gas["Densities"][...], gas["Density"][...])
        assert gas["Pressure"].attrs["U_t exponent"][0] == -2.0
        assert f["WallParticles/Coordinates"].shape[0] == (~fluid).sum()
    back = sph.read_snapshot(path)
    assert np.array_equal(back["positions"], csv["positions"][fluid]) and back["dimension"] == 2


def test_hdf5_frames_open_with_swiftsimio(tmp_path):
    """SWIFT's own reader takes the frames, with their units."""
    import swiftsimio

    sets = ("end_time=0.002", "output.interval=0.002", "output.csv=true", "output.hdf5=true", 'output.png="none"')
    done = cli_run(tmp_path / "r", "hydrostatic-3d", *sets)
    assert done.returncode == 0, done.stderr
    data = swiftsimio.load(str(tmp_path / "r" / "frames" / "frame_00001.hdf5"))
    assert data.metadata.n_gas == 8000
    assert float(data.metadata.t.to("s").value) == pytest.approx(0.002)
    assert np.allclose(data.metadata.boxsize.to("m").value, [0.6, 0.6, 0.7])
    csv = sph.read_snapshot(tmp_path / "r" / "frames" / "frame_00001.csv")
    fluid = np.isin(csv["ids"], data.gas.particle_ids.value.astype(np.uint64))
    assert np.array_equal(data.gas.coordinates.to("m").value, csv["positions"][fluid])
    assert np.allclose(data.gas.densities.to("kg/m**3").value, csv["densities"][fluid], rtol=1e-15, atol=0)
    assert np.allclose(data.gas.pressures.to("Pa").value, csv["pressures"][fluid], rtol=1e-15, atol=0)
