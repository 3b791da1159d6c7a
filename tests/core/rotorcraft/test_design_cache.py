"""The design family's disk cache: data only (npz + JSON), atomic, bounded, self-healing."""

from __future__ import annotations

import json
import os
import pickle

import numpy as np
import pytest

from core.flight.mission import Mission, Segment
from core.flight.simulate import simulate
from core.rotorcraft import design as dsg
from core.rotorcraft.design import DesignConfig, design_family

CFG = DesignConfig()


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MRTRACK_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("MRTRACK_CACHE_MB", raising=False)
    return tmp_path / "cache"


class Planted:
    """Unpickling this runs code: it creates the file ``marker``."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def same_family(a, b) -> None:
    assert a.config == b.config and a.reports == b.reports
    np.testing.assert_array_equal(a.norms, b.norms)
    np.testing.assert_array_equal(a.fit.coeffs, b.fit.coeffs)
    for Ka, Kb in zip(a.controllers, b.controllers):
        for M in "ABCD":
            np.testing.assert_array_equal(getattr(Ka, M), getattr(Kb, M))
    for ta, tb in zip(a.trims, b.trims):
        np.testing.assert_array_equal(ta.u_C, tb.u_C)
        assert ta.params == tb.params


def test_round_trip_flies_the_same(cache):
    fresh = design_family(CFG)
    files = sorted(p.name for p in cache.iterdir())
    key = CFG.key()
    assert files == [f"family-{key}.json", f"family-{key}.npz"]
    with np.load(cache / f"family-{key}.npz", allow_pickle=False) as z:  # plain arrays only
        assert all(z[k].dtype != object for k in z.files)
    loaded = design_family(CFG)
    assert loaded is not fresh
    same_family(loaded, fresh)
    hop = Mission("hop", (Segment("line", 4.0, 1.0, gamma=0.2),), 1.0)
    np.testing.assert_array_equal(simulate(loaded, hop).x, simulate(fresh, hop).x)


def test_a_planted_pickle_is_never_loaded(cache, tmp_path):
    marker = tmp_path / "pwned"
    cache.mkdir()
    key = CFG.key()
    payload = pickle.dumps(Planted(marker))
    (cache / f"family-{key}.pkl").write_bytes(payload)  # the old format's path
    (cache / f"family-{key}.npz").write_bytes(payload)  # and the new one's
    (cache / f"family-{key}.json").write_text(json.dumps({"format": dsg.CACHE_FORMAT, "npz_sha256": "x"}))
    fam = design_family(CFG)
    assert not marker.exists() and fam.config == CFG and len(fam.controllers) == 11
    # an npz holding an object (pickled) array with a matching hash is refused by allow_pickle=False
    import hashlib
    import io

    buf = io.BytesIO()
    np.savez(buf, a0=np.array([Planted(marker)], dtype=object))
    raw = buf.getvalue()
    (cache / f"family-{key}.npz").write_bytes(raw)
    (cache / f"family-{key}.json").write_text(json.dumps({
        "format": dsg.CACHE_FORMAT, "npz_sha256": hashlib.sha256(raw).hexdigest(),
        "family": {"__array__": 0}}))
    fam = design_family(CFG)
    assert not marker.exists() and len(fam.controllers) == 11
    assert not (cache / f"family-{key}.pkl").exists()  # the old format is evicted, never read


def test_an_entry_of_another_version_or_shape_is_recomputed(cache):
    design_family(CFG)
    key = CFG.key()
    js = cache / f"family-{key}.json"
    meta = json.loads(js.read_text())
    js.write_text(json.dumps({**meta, "format": dsg.CACHE_FORMAT + 1}))
    assert dsg._cache_load(CFG) is None
    fam = design_family(CFG)  # designed again and stored in the current format
    assert json.loads(js.read_text())["format"] == dsg.CACHE_FORMAT
    # the right hash but one controller cut to a shorter period
    arrays = dict(np.load(cache / f"family-{key}.npz", allow_pickle=False))
    meta = json.loads(js.read_text())
    ctrl = meta["family"]["fields"]["controllers"]["__tuple__"][0]["fields"]
    for M in "ABCD":
        i = ctrl[M]["__array__"]
        arrays[f"a{i}"] = arrays[f"a{i}"][:5]
    import hashlib
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    (cache / f"family-{key}.npz").write_bytes(buf.getvalue())
    js.write_text(json.dumps({**meta, "npz_sha256": hashlib.sha256(buf.getvalue()).hexdigest()}))
    assert dsg._cache_load(CFG) is None
    again = design_family(CFG)
    same_family(again, fam)
    (cache / f"family-{key}.json").write_text("{not json")
    assert dsg._cache_load(CFG) is None and design_family(CFG).config == CFG


def test_a_failed_write_leaves_no_temporary_file(cache, monkeypatch):
    def fail(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(dsg.os, "replace", fail)
    fam = design_family(CFG)  # the design is still returned
    assert fam.config == CFG
    assert list(cache.iterdir()) == []  # neither the entry nor any temporary file


def test_the_cache_is_bounded_least_recently_used_first(cache, monkeypatch):
    cfgs = [DesignConfig(position_period=T) for T in (0.2, 0.4, 0.1)]
    design_family(cfgs[0])
    one = sum(p.stat().st_size for p in cache.iterdir())
    design_family(cfgs[1])
    for c, t in ((cfgs[0], 1), (cfgs[1], 2)):  # the first entry the oldest ...
        for ext in ("npz", "json"):
            os.utime(cache / f"family-{c.key()}.{ext}", (t, t))
    assert dsg._cache_load(cfgs[0]) is not None  # ... until it is used again: now the second is
    monkeypatch.setenv("MRTRACK_CACHE_MB", str(2.5 * one / 1e6))  # room for two entries
    design_family(cfgs[2])
    left = {p.name for p in cache.iterdir()}
    assert left == {f"family-{c.key()}.{ext}" for c in (cfgs[0], cfgs[2]) for ext in ("npz", "json")}
    assert dsg._cache_limit_bytes() == pytest.approx(2.5 * one)
    monkeypatch.setenv("MRTRACK_CACHE_MB", "")
    assert dsg._cache_limit_bytes() == 500e6


def test_a_lookup_of_the_cache_never_designs_and_the_worker_says_when_it_only_loaded(cache):
    """cached_family is None until design_family has stored the family, then the same family; the
    dashboard's worker reports a family loaded from the disk cache as not designed now."""
    from app.runtime import jobs

    cfg = DesignConfig(speed=1.0, position_period=0.3)
    assert dsg.cached_family(cfg) is None
    saved = dict(jobs._families)
    try:
        jobs._families.clear()
        fam, designed = jobs._family(-1, cfg, 0.0, 1.0)
        assert designed and dsg.cached_family(cfg) is not None
        same_family(dsg.cached_family(cfg), fam)
        jobs._families.clear()  # another worker process: only the disk cache holds it
        again, designed = jobs._family(-1, cfg, 0.0, 1.0)
        assert not designed
        same_family(again, fam)
    finally:
        jobs._families.clear()
        jobs._families.update(saved)
