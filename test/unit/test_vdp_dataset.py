"""The offline data set: ranges, dtypes, labels and the npz format tf_node's offline stage reads."""
import numpy as np

from tf_node.studies.vdp import dataset, oscillator


def test_make_writes_uniform_labelled_float32(tmp_path):
    paths = dataset.make(str(tmp_path), train=500, test=200, seed=3)
    train, test = np.load(paths["train"]), np.load(paths["test"])
    assert set(train.files) == {"input_0", "target"}
    assert train["input_0"].shape == (500, 2) and test["input_0"].shape == (200, 2)
    for data in (train, test):
        assert data["input_0"].dtype == np.float32 and data["target"].dtype == np.float32
        assert np.abs(data["input_0"]).max() <= dataset.HALF_WIDTH
        np.testing.assert_allclose(data["target"], oscillator.field(data["input_0"].astype(float)), rtol=1e-5,
                                   atol=1e-5)
    # uniform: each quadrant holds about a quarter, the range is used up to the edges
    quadrants = np.histogram2d(*train["input_0"].T, bins=2)[0]
    assert quadrants.min() > 90
    assert np.abs(train["input_0"]).max() > 2.4
    assert not np.isin(train["input_0"][:, 0], test["input_0"][:, 0]).any()


def test_same_seed_same_data(tmp_path):
    a = dataset.make(str(tmp_path / "a"), train=50, test=20, seed=1)
    b = dataset.make(str(tmp_path / "b"), train=50, test=20, seed=1)
    np.testing.assert_array_equal(np.load(a["train"])["input_0"], np.load(b["train"])["input_0"])
