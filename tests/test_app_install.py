"""The project installed the way the Dockerfile installs it (non-editable), then ``mrtrack serve``.

A fresh venv gets the project itself by ``pip install`` of a clean copy of the
source tree, so nothing here imports the checkout. The dependencies are not
downloaded again: they are the ones of the interpreter that runs the tests,
wherever they live. With --system-site-packages the venv sees the base
interpreter's (CI: system Python with the dependencies); when pytest itself runs
inside a venv (the README's recipe), the base interpreter lacks them (Debian's
python3 has no numpy), so that venv's own site-packages are added by a .pth file.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
IGNORE = shutil.ignore_patterns(".git", "*.egg-info", "build", "dist", "__pycache__", "exports", ".venv*",
                                ".pytest_cache", "docs")


def _dependency_dirs() -> list[str]:
    """The site-packages folders the running interpreter imports from, when it runs in a venv
    (a venv made with --system-site-packages from the base interpreter would not see them)."""
    if sys.prefix == sys.base_prefix:
        return []
    return [p for p in sys.path if p and os.path.isdir(p) and Path(p).name in ("site-packages", "dist-packages")
            and Path(p).resolve().is_relative_to(Path(sys.prefix).resolve())]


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
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(env_dir)], check=True, timeout=120)
    py = env_dir / "bin" / "python"
    deps = _dependency_dirs()
    if deps:  # appended after the venv's own site-packages: the installed project still comes first
        purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 capture_output=True, text=True, check=True, timeout=60).stdout.strip()
        Path(purelib, "_mrtrack_test_dependencies.pth").write_text("\n".join(deps) + "\n")
    # the Dockerfile's `pip install .`: with build isolation (setuptools and wheel from the index)
    # unless the build tools are already here
    isolation = ["--no-build-isolation"] if _have_build_tools(py) else []
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--no-deps", "--ignore-installed", *isolation,
                    str(src)], check=True, timeout=300, cwd=tmp)
    # the Dockerfile's build-time compile (numba, into $MRTRACK_CACHE as the tests set it)
    subprocess.run([str(py), "-c", "from core.simulate import warm_up; warm_up()"], check=True, timeout=600, cwd=tmp)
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
    from app import scene

    assert scene.MESH == ROOT / "static" / "helicopter.glb" and scene.MESH.is_file()
    assert not (ROOT / "app" / "static").exists()


def test_dockerfile_copies_every_folder_the_build_installs():
    """The image's `pip install .` sees what pyproject.toml packages: core, app and static/ (no daemon
    is needed to check that the Dockerfile copies them)."""
    import tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    sources = {p.split(".")[0] for p in cfg["packages"]} | {d.split("/")[0] for d in cfg["package-dir"].values()}
    copied = {line.split()[1].rstrip("/") for line in (ROOT / "Dockerfile").read_text().splitlines()
              if line.startswith("COPY ")}
    assert sources <= copied, f"the Dockerfile does not copy {sorted(sources - copied)}"
    assert sources == {"core", "app", "static"}


def test_readme_docker_volume_example_matches_the_image():
    """The README's `-v` example mounts the image's export folder, and names the user id that writes it."""
    import re

    docker = (ROOT / "Dockerfile").read_text()
    readme = (ROOT / "README.md").read_text()
    uid = re.search(r"useradd [^\n]*--uid (\d+)", docker).group(1)
    export_dir = re.search(r'"--export-dir", "([^"]+)"', docker).group(1)
    run = re.search(r"docker run [^\n]*-v \"\$PWD/exports:([^\"]+)\" mrtrack", readme)
    assert run and run.group(1) == export_dir
    assert f"chown {uid} exports" in readme and f"uid {uid}" in readme
    assert "reverse proxy with authentication" in readme
