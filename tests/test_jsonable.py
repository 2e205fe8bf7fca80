"""One JSON converter for every output: numpy values, tuples, sets, dataclasses; NaN as null."""

import dataclasses
import json
import math

import numpy as np

from aerowarp.jsonable import dumps, jsonable


@dataclasses.dataclass
class Fit:
    value: float
    tags: set


def test_results_become_strict_json():
    data = {"modulus_pa": np.float64(1.2e8), "n": np.int32(3), "curve": np.array([0.0, np.nan]),
            "pair": (1, 2), "fit": Fit(math.inf, {"b", "a"}), 7: None}
    assert json.loads(dumps(data)) == {"modulus_pa": 1.2e8, "n": 3, "curve": [0.0, None], "pair": [1, 2],
                                       "fit": {"value": None, "tags": ["a", "b"]}, "7": None}


def test_run_records_keep_their_missing_values_as_floats():
    kept = jsonable({"stress_at_77_pa": np.float64(np.nan)}, keep_nan=True)["stress_at_77_pa"]
    assert isinstance(kept, float) and math.isnan(kept)
