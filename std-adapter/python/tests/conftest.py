"""Real views for the tests: a few categories of the restaurant dataset (PCD views in one
``.tar.xz`` per category under ``$LENSE_SHARED/datasets/restaurant``, default the
``shared`` folder beside the repository), unpacked once per run and read with
``lense.read_cloud``."""

import os
import pathlib
import tarfile

import pytest

import lense

REPO = pathlib.Path(__file__).resolve().parents[3]
SHARED = pathlib.Path(os.environ.get("LENSE_SHARED", REPO.parent / "shared"))
RESTAURANT = SHARED / "datasets" / "restaurant"

# Objects of different shapes (a bowl, a can, a fork, a plate) and one kept unseen.
CATEGORIES = ["bowl", "cocacola", "fork", "plate"]
UNSEEN = "juice"


def _view_number(path):
    return int(path.stem.rsplit("_", 1)[1])


@pytest.fixture(scope="session")
def views(tmp_path_factory):
    """``views(category, count)``: ``count`` views of ``category`` spread over its
    sequence, as ``(N, 6)`` arrays."""
    if not RESTAURANT.is_dir():
        pytest.fail(f"the restaurant dataset is missing: {RESTAURANT} (set LENSE_SHARED)")
    root = tmp_path_factory.mktemp("restaurant")
    unpacked = {}

    def get(category, count):
        if category not in unpacked:
            with tarfile.open(RESTAURANT / f"{category}.tar.xz") as archive:
                members = [m for m in archive.getmembers() if m.isfile()]
                for m in members:
                    if m.name.endswith(".pcd") and ".." not in m.name:
                        # The "data" filter where this Python has it (3.11.4+).
                        extra = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}
                        archive.extract(m, root, **extra)
            files = sorted((root / category).glob("*.pcd"), key=_view_number)
            assert files, f"no PCD views in {category}.tar.xz"
            unpacked[category] = files
        files = unpacked[category]
        step = max(1, len(files) // count)
        return [lense.read_cloud(f) for f in files[::step][:count]]

    return get
