def test_free_bounds_in_free_order():
    import numpy as np

    from exoopt.optimize.core.problem import free_bounds

    lo, hi = free_bounds({"a": (1.0, 2.0), "b": (-3.0, 4.0), "c": (0.0, 9.0)}, ("c", "a"))
    assert lo.tolist() == [0.0, 1.0] and hi.tolist() == [9.0, 2.0] and lo.dtype == np.float64
