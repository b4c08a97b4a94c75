"""Accuracy metrics of the paper's Table 1 (design notes section 5)."""
import numpy as np


def r_squared(reference, prediction) -> float:
    """R^2 = 1 - sum((y - y_hat)^2) / sum((y - mean y)^2)."""
    y, yh = np.asarray(reference, float), np.asarray(prediction, float)
    return float(1.0 - np.sum((y - yh) ** 2) / np.sum((y - y.mean()) ** 2))


def raae(reference, prediction) -> float:
    """Relative average absolute error: sum |y - y_hat| / (n sigma_y)."""
    y, yh = np.asarray(reference, float), np.asarray(prediction, float)
    return float(np.sum(np.abs(y - yh)) / (y.size * y.std()))
