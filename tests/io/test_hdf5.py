from __future__ import annotations


import h5py
import numpy as np
import pytest

from mocapdmp.core import Dataset, FileFormatError, OutputExistsError, SchemaVersionError, SkeletonMismatchError
from mocapdmp.io import add_motions, read_amc, read_dataset, write_dataset
from mocapdmp.io.hdf5 import DATASET_FORMAT, DATASET_SCHEMA


@pytest.fixture()
def two(tiny_skeleton, tiny_amc):
    a = read_amc(tiny_amc, tiny_skeleton, fps=30, label="walk")
    b = a.replace(name="b", label=None, values=a.values * 2)
    return a, b


def test_round_trip_and_attributes(two, tmp_path, tiny_asf):
    a, b = two
    path = write_dataset(tmp_path / "d.h5", Dataset(skeleton=a.skeleton, motions=(a, b)))
    with h5py.File(path) as f:
        assert f.attrs["format"] == DATASET_FORMAT
        assert int(f.attrs["schema_version"]) == DATASET_SCHEMA == 2
        assert f.attrs["created_by"].startswith("mocapdmp ")
        g = f["motions/tiny"]
        assert g.attrs["fps"] == 30 and g.attrs["label"] == "walk" and g.attrs["angle_unit"] == "deg"
        assert g.attrs["source_sha256"] == a.source_sha256
        assert g["values"].fletcher32 and g["values"].compression is None and g["values"].chunks[1] == 10
        assert f["skeleton/bones"]["name"][1] == b"lfemur"
    d = read_dataset(path)
    assert d.names == ("tiny", "b")
    np.testing.assert_array_equal(d.motion("b").values, b.values)
    assert d.motion("b").label is None and d.motion("tiny").label == "walk"
    assert d.skeleton.asf_text.encode() == tiny_asf.read_bytes()


def test_add_refuses_clash_and_keeps_file(two, tmp_path):
    a, b = two
    path = add_motions(tmp_path / "d.h5", [a])
    before = path.read_bytes()
    with pytest.raises(OutputExistsError, match="already holds motion 'tiny'"):
        add_motions(path, [b, a])
    assert path.read_bytes() == before
    add_motions(path, [b])
    assert read_dataset(path).names == ("tiny", "b")
    add_motions(path, [a.replace(values=a.values + 1)], force=True)
    np.testing.assert_array_equal(read_dataset(path).motion("tiny").values, a.values + 1)
    assert not list(tmp_path.glob(".*tmp"))


def test_add_refuses_other_skeleton(two, tmp_path, walk_120):
    path = add_motions(tmp_path / "d.h5", [two[0]])
    with pytest.raises(SkeletonMismatchError):
        add_motions(path, [walk_120])


def test_newer_schema_refused(two, tmp_path):
    path = add_motions(tmp_path / "d.h5", [two[0]])
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(SchemaVersionError, match="schema version 99 .* newer .*upgrade mocapdmp"):
        read_dataset(path)


def test_foreign_files(tmp_path):
    txt = tmp_path / "x.h5"
    txt.write_text("not hdf5")
    with pytest.raises(FileFormatError, match="not an HDF5 file"):
        read_dataset(txt)
    other = tmp_path / "o.h5"
    with h5py.File(other, "w") as f:
        f["x"] = 1
    with pytest.raises(FileFormatError, match="not a mocapdmp file"):
        read_dataset(other)


def test_interrupted_write_leaves_old_file(two, tmp_path, monkeypatch):
    a, b = two
    path = add_motions(tmp_path / "d.h5", [a])
    before = path.read_bytes()
    import mocapdmp.io.hdf5 as hdf5

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(hdf5, "write_motion", boom)
    with pytest.raises(KeyboardInterrupt):
        add_motions(path, [b])
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]
