"""fastbsdf.load against bsdfquery, on every BSDF file of the suite (and of
../shared/data when present): the same values to 1e-6 relative."""
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import fastbsdf
from conftest import DATA, SHARED


def xml_files():
    files = sorted((DATA / "bsdf").glob("*.xml"))
    if SHARED.exists():
        files += sorted(SHARED.rglob("*.xml"))
    return files


def directions(n, seed):
    rng = np.random.default_rng(seed)
    t = np.degrees(np.arccos(np.sqrt(rng.random(n))))  # cosine-spread polar angles
    return np.column_stack([t, rng.random(n) * 360])


@pytest.mark.parametrize("path", xml_files(), ids=lambda p: p.name)
def test_eval_and_dh_match_bsdfquery(path, tool):
    b = fastbsdf.load(path)
    # Incident on both sides, exiting on both: reflection and transmission pairs.
    inc = directions(60, 1)
    inc[30:, 0] = 180 - inc[30:, 0]
    out = directions(60, 2)
    out[::2, 0] = 180 - out[::2, 0]
    lines = "".join(f"{a[0]:.10g} {a[1]:.10g} {c[0]:.10g} {c[1]:.10g}\n" for a, c in zip(inc, out))
    lines += "".join(f"{a[0]:.10g} {a[1]:.10g}\n" for a in inc)
    r = subprocess.run([tool("bsdfquery"), str(path)], input=lines, capture_output=True, text=True, check=True)
    rows = [list(map(float, l.split())) for l in r.stdout.splitlines() if l.strip()]
    assert len(rows) == 120
    f = b.eval(inc, out)
    ref_f = np.array([row[0] for row in rows[:60]])
    np.testing.assert_allclose(f, ref_f, rtol=1e-6, atol=1e-12)
    dh = b.dh(inc)
    ref_dh = np.array([row[0] for row in rows[60:]])
    np.testing.assert_allclose(dh, ref_dh, rtol=1e-6, atol=1e-12)
    # Unit vectors give what degrees give.
    t, p = np.radians(inc[:, 0]), np.radians(inc[:, 1])
    v = np.column_stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
    t, p = np.radians(out[:, 0]), np.radians(out[:, 1])
    w = np.column_stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
    np.testing.assert_allclose(b.eval(v, w), f, rtol=1e-12)


def klems_files():
    return [p for p in xml_files() if "klems" in p.name]


@pytest.mark.parametrize("path", klems_files(), ids=lambda p: p.name)
def test_klems_is_the_stored_matrix(path):
    b = fastbsdf.load(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        pytest.skip("not well-formed XML (libBSDF and fastbsdf recover it; ElementTree does not)")
    ns = {"w": root.tag.split("}")[0][1:]} if root.tag.startswith("{") else {}
    q = (lambda tag: f"w:{tag}") if ns else (lambda tag: tag)
    checked = 0
    for block in root.iter(f"{{{ns['w']}}}WavelengthDataBlock" if ns else "WavelengthDataBlock"):
        name = block.find(q("WavelengthDataDirection"), ns).text.strip()
        values = np.array(block.find(q("ScatteringData"), ns).text.replace(",", " ").split(), dtype=float)
        try:
            k = b.klems(name)
        except ValueError:
            continue  # a block of another band
        if k.size != values.size:
            continue
        # The file lists a row per incident patch (genBSDF's and WINDOW's layout).
        if np.array_equal(k.T.ravel(), values) or np.array_equal(k.ravel(), values):
            checked += 1
    assert checked >= 1


def test_blocks_bands_geometry_material():
    b = fastbsdf.load(DATA / "bsdf" / "frads_blinds30_klems.xml")
    assert "Transmission Back" in b.blocks
    assert b.bands == ["Visible"]
    assert b.structure == "Columns"
    assert b.material["width"] > 0
    k = b.klems("Transmission Back")
    assert k.shape == (145, 145)
    with pytest.raises(ValueError, match="unknown block"):
        b.klems("Sideways")
    with pytest.raises(ValueError, match="no band 'Solar'"):
        b.eval([[0, 0]], [[180, 0]], band="Solar")


def test_hh_and_sample():
    b = fastbsdf.load(DATA / "bsdf" / "frads_blinds30_klems.xml")
    hh = b.hh("Transmission Back")
    assert 0 < hh < 1
    # sample: weights are the total albedo for the incidence (dh), directions unit.
    n = 2000
    rng = np.random.default_rng(5)
    inc = np.tile([[20.0, 40.0]], (n, 1))
    d, w = b.sample(inc, rng.random(n), rng.random((n, 2)))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-9)
    np.testing.assert_allclose(w, b.dh([[20.0, 40.0]])[0], rtol=1e-9)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        fastbsdf.load(tmp_path / "nothing.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<WindowElement><Optical>")
    with pytest.raises(ValueError, match="bad.xml"):
        fastbsdf.load(bad)
