"""The FMU bridge's bytecode cache (fmu_src/native/fmi2_bridge.py, _pyc_root / _CachedSourceLoader): never a
folder relative to the host's working directory, nothing half-written left when the cache cannot be written."""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def bridge():
    spec = importlib.util.spec_from_file_location("_bridge_under_test", ROOT / "fmu_src" / "native" / "fmi2_bridge.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_no_home_means_no_cache_not_a_folder_in_the_cwd(bridge, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("TORQUEDRAG_PYC_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", "")
    assert bridge._pyc_root() is None
    assert list(tmp_path.iterdir()) == []          # nothing created under the host's working directory
    monkeypatch.setenv("TORQUEDRAG_PYC_DIR", str(tmp_path / "pyc"))
    assert bridge._pyc_root() == str(tmp_path / "pyc")


def test_unwritable_cache_leaves_no_temporary_file(bridge, tmp_path, monkeypatch):
    # the cache write fails (as on a full disk): the module still loads, and no *.tmp stays behind
    src = tmp_path / "mod_x.py"
    src.write_text("VALUE = 42\n")
    cache = tmp_path / "cache"
    cache.mkdir()
    loader_cls = type("_L", (bridge._CachedSourceLoader,), {"root": str(cache)})
    real_replace = os.replace

    def failing_replace(a, b):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(bridge.os, "replace", failing_replace)
    loader = loader_cls("mod_x", str(src))
    code = loader.get_code("mod_x")
    ns: dict = {}
    exec(code, ns)
    assert ns["VALUE"] == 42
    assert list(cache.iterdir()) == []
    monkeypatch.setattr(bridge.os, "replace", real_replace)
    loader.get_code("mod_x")                        # a writable cache: one pyc, no temporary
    assert [p.suffix for p in cache.iterdir()] == [".pyc"]
