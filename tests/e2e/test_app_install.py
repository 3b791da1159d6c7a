"""The project as a user installs it: its wheel in a fresh venv (never editable), then every module
imported and the smallest real job of every ``mrtrack`` command run, from a folder outside the checkout.

The wheel is built from a clean copy of the source tree, which is deleted once
the wheel is installed, so nothing here imports the checkout. The dependencies are not
downloaded again: they are the ones of the interpreter that runs the tests (its
venv's site-packages in the README's recipe, the system's in CI), named in a .pth
file of the new venv, which does not run their own .pth files: the checkout's
editable install cannot stand in for a module missing from the wheel.
"""

from __future__ import annotations

import os
import shlex
import shutil
import signal
import site
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.support.paths import ROOT

pytestmark = pytest.mark.e2e  # a venv installed from the checkout, its mrtrack commands run

IGNORE = shutil.ignore_patterns(".git", "*.egg-info", "build", "dist", "__pycache__", "exports", ".venv*",
                                ".pytest_cache", "docs")


def _dependency_dirs() -> list[str]:
    """The site-packages folders the running interpreter imports its dependencies from: its venv's
    when it runs in one (the README's recipe), else the system's (CI)."""
    if sys.prefix != sys.base_prefix:
        return [p for p in sys.path if p and os.path.isdir(p) and Path(p).name in ("site-packages", "dist-packages")
                and Path(p).resolve().is_relative_to(Path(sys.prefix).resolve())]
    return [p for p in [*site.getsitepackages(), site.getusersitepackages()] if os.path.isdir(p)]


def _have_build_tools(py: Path) -> bool:
    """setuptools >= 68 and wheel importable by the venv's own interpreter (what a build without isolation needs)."""
    code = "import setuptools, wheel, sys; sys.exit(0 if int(setuptools.__version__.split('.')[0]) >= 68 else 1)"
    return subprocess.run([str(py), "-c", code], capture_output=True, timeout=60).returncode == 0


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=IGNORE)
    env_dir = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True, timeout=120)
    py = env_dir / "bin" / "python"
    # The dependencies' folders, appended by a .pth after the venv's own site-packages: a folder named
    # in a .pth has its own .pth files ignored, so the checkout's editable install (a .pth and an
    # import hook in those folders, `pip install -e`) cannot serve a module the wheel left out.
    deps = _dependency_dirs()
    if deps:
        purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 capture_output=True, text=True, check=True, timeout=60).stdout.strip()
        Path(purelib, "_mrtrack_test_dependencies.pth").write_text("\n".join(deps) + "\n")
    # the wheel, built from the clean copy (with build isolation, setuptools and wheel from the index,
    # unless the build tools are already here), then installed as a user installs it
    isolation = ["--no-build-isolation"] if _have_build_tools(py) else []
    subprocess.run([str(py), "-m", "pip", "wheel", "--quiet", "--no-deps", *isolation, "-w", str(tmp / "dist"),
                    str(src)], check=True, timeout=300, cwd=tmp)
    wheel, = (tmp / "dist").glob("multirate_tracking-*.whl")
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--no-deps", "--ignore-installed", str(wheel)],
                   check=True, timeout=300, cwd=tmp)
    shutil.rmtree(src)  # nothing below can import the copy
    # the Dockerfile's build-time compile (numba, into $MRTRACK_CACHE as the tests set it)
    subprocess.run([str(py), "-c", "from app.runtime.warm import warm_up; warm_up()"], check=True, timeout=600, cwd=tmp)
    return env_dir


def _site_app(env_dir: Path) -> Path:
    out = subprocess.run([str(env_dir / "bin" / "python"), "-c", "import app; print(app.__file__)"],
                         capture_output=True, text=True, check=True, cwd=env_dir, timeout=60)
    return Path(out.stdout.strip()).parent


def test_installed_not_editable(venv):
    app_dir = _site_app(venv)
    assert str(app_dir).startswith(str(venv)), f"app imported from {app_dir}, not from the venv"


def test_installed_package_ships_the_mesh(venv):
    assert (_site_app(venv) / "static" / "helicopter.glb").is_file()


def test_serve_answers_http_200(venv, tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([str(venv / "bin" / "mrtrack"), "serve", "--host", "0.0.0.0", "--port", str(port),
                             "--export-dir", str(tmp_path / "exports")],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        deadline = time.monotonic() + 60
        status = None
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as r:
                    status = r.status
                    break
            except OSError:
                time.sleep(0.3)
        assert status == 200, f"no HTTP 200 from mrtrack serve (exit {proc.poll()})"
        lines = []
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "designed and flown" in line or not line:
                break
        done = [ln for ln in lines if "paper-ramp designed and flown" in ln]
        assert done, "".join(lines)
        launch_s = float(done[0].split("flown")[1].split()[0])
        assert launch_s < 10.0, f"paper-ramp took {launch_s} s from launch to its first flight"
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0


def test_the_source_tree_serves_the_top_level_static_folder():
    """In a checkout the assets come from static/ (the design card's top level); no copy in app/."""
    from app.view import scene

    assert scene.MESH == ROOT / "static" / "helicopter.glb" and scene.MESH.is_file()
    assert not (ROOT / "app" / "static").exists()


def _source_modules() -> list[str]:
    """Every module of the source tree's core/ and app/, found by walking the folders (not the
    installed package, so a module the wheel left out is still asked for)."""
    names = []
    for top in ("core", "app"):
        for path in sorted((ROOT / top).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if "__pycache__" in parts or parts[-1] == "__main__":  # __main__ runs the command line
                continue
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_every_module_of_the_source_tree_imports_from_the_install(venv, tmp_path):
    names = _source_modules()
    assert {"core.studies.campaign", "core.studies.campaign.store", "app.cli.campaign", "app.session.robustness"} <= set(names)
    code = ("import importlib, sys, json\nbad = {}\nfor n in sys.argv[1:]:\n    try:\n"
            "        m = importlib.import_module(n)\n        if not m.__file__.startswith(sys.prefix):\n"
            "            bad[n] = 'imported from ' + m.__file__\n"
            "    except Exception as e:\n        bad[n] = f'{type(e).__name__}: {e}'\nprint(json.dumps(bad))\n")
    r = subprocess.run([str(venv / "bin" / "python"), "-c", code, *names], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert r.returncode == 0, r.stderr
    import json

    assert json.loads(r.stdout.strip().splitlines()[-1]) == {}, f"of {len(names)} modules"


CAMPAIGN = 'name = "three"\nmissions = ["paper-ramp"]\n[factors]\nseeds = 3\n'


def _mrtrack(venv: Path, cwd: Path, *argv: str, timeout: float = 600) -> subprocess.CompletedProcess:
    r = subprocess.run([str(venv / "bin" / "mrtrack"), *argv], cwd=cwd, capture_output=True, text=True,
                       timeout=timeout, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert r.returncode == 0, f"mrtrack {' '.join(argv)} exited {r.returncode}:\n{r.stderr[-3000:]}"
    return r


def test_the_smallest_job_of_every_command_runs_from_the_install(venv, tmp_path):
    """From a folder outside the checkout; `serve` has its own test above. Each command's output is read
    back, so a command that exits 0 having done nothing fails."""
    import json

    ok = lambda name: json.loads((tmp_path / name).read_text())  # noqa: E731
    _mrtrack(venv, tmp_path, "--version")
    _mrtrack(venv, tmp_path, "trim", "--speed", "5", "--gamma-deg", "10", "--yaw-rate-deg", "5", "--json", "trim.json")
    assert ok("trim.json")
    _mrtrack(venv, tmp_path, "table1", "--json", "table1.json")
    assert ok("table1.json")
    _mrtrack(venv, tmp_path, "check", "--json", "check.json")
    assert ok("check.json")
    _mrtrack(venv, tmp_path, "simulate", "--mission", "paper-ramp", "--out", "ramp.npz", "--json", "sim.json")
    assert (tmp_path / "ramp.npz").stat().st_size > 1000 and ok("sim.json")
    _mrtrack(venv, tmp_path, "sweep", "--position-periods", "0.4,1.0", "--json", "sweep.json")
    assert ok("sweep.json")
    _mrtrack(venv, tmp_path, "figures", "--out", "figs")
    assert any(p.suffix == ".pdf" for p in (tmp_path / "figs").iterdir())
    _mrtrack(venv, tmp_path, "calibrate", "--max-evaluations", "2", "--out", "cal.toml", "--json", "cal.json")
    assert ok("cal.json")

    (tmp_path / "three.toml").write_text(CAMPAIGN)
    _mrtrack(venv, tmp_path, "campaign", "three.toml", "--out", "camp", "--workers", "1", "--json", "camp.json")
    assert ok("camp.json")["written"] == 3
    _mrtrack(venv, tmp_path, "campaign-report", "camp", "--json", "report.json")
    report = json.loads((tmp_path / "camp" / "report" / "campaign_report.json").read_text())
    assert report["rows"] == 3
    fly = shlex.split(report["worst"][0]["command"])
    assert fly[:2] == ["mrtrack", "campaign-fly"]
    _mrtrack(venv, tmp_path, *fly[1:], "--json", "fly.json")
    assert ok("fly.json")["matches_table"] is True
