"""The history sum of the Duhamel convolution (paper Eq. 18), exact and fast.

With mu_i = (lambda_i + lambda_{i+1}) dt / 2 the elastic coordinates are
  q_{n+1} = sum_{i=0}^{n} H_{n+1-i} mu_i = history_{n+1} + H_1 mu_n,
  history_{n+1} = sum_{i=0}^{n-1} H_{n+1-i} mu_i   (lags >= 2: only known inputs).
Summed directly this is O(N^2) in the number of steps. ``PartitionedHistory`` evaluates the
same sum with a uniformly-doubling partition of the kernel (Gardner 1995): lags
[2, 2+B) directly each step, and lag segments of length L = B, 2B, 4B, ... by FFT once
every L steps, when an input block of that length completes. Exact to round-off, and
O(N log N) work.
"""
import numpy as np
import scipy.fft


class DirectHistory:
    """Reference implementation: the literal sum, O(N) per step."""

    def __init__(self, H: np.ndarray, capacity: int):
        self.H = H
        self.mu = np.zeros((capacity, H.shape[1]))
        self.count = 0

    def push(self, mu: np.ndarray) -> None:
        self.mu[self.count] = mu
        self.count += 1

    def history(self) -> np.ndarray:
        k = self.count
        lags = np.arange(2, min(k + 1, self.H.shape[2] - 1) + 1)  # lags past the IRF's end add nothing
        return np.einsum("oil,li->o", self.H[:, :, lags], self.mu[k + 1 - lags])


class PartitionedHistory:
    """Same sum as DirectHistory, by partitioned FFT convolution."""

    def __init__(self, H: np.ndarray, capacity: int, block: int = 16):
        n_out, n_in, n_t = H.shape
        self.block, self.count = block, 0
        self.mu = np.zeros((capacity, n_in))
        self.acc = np.zeros((capacity + 2, n_out))  # far-field contributions per output index
        self.near = np.ascontiguousarray(np.moveaxis(H[:, :, 2:2 + block], 2, 0))  # (B, o, i), lag 2+r
        self.segments = []  # (length L, first lag, kernel spectrum (L+1, o, i))
        L, first = block, 2 + block
        while first < min(n_t, capacity + 2):
            # transform along H's contiguous time axis (zero-padded to 2L), then store by frequency
            spectrum = scipy.fft.rfft(H[:, :, first:first + L], n=2 * L, axis=-1, workers=-1)
            self.segments.append((L, first, np.ascontiguousarray(np.moveaxis(spectrum, 2, 0))))
            first += L
            L *= 2

    def push(self, mu: np.ndarray) -> None:
        self.mu[self.count] = mu
        self.count += 1
        for L, first, spectrum in self.segments:
            if self.count % L:
                continue
            start = self.count - L  # the input block [start, count) just completed
            u = np.fft.rfft(self.mu[start:self.count], n=2 * L, axis=0)  # (L+1, i)
            y = np.fft.irfft(np.einsum("foi,fi->fo", spectrum, u), n=2 * L, axis=0)[: 2 * L - 1]
            lo = start + first
            hi = min(lo + 2 * L - 1, self.acc.shape[0])
            if hi > lo:
                self.acc[lo:hi] += y[: hi - lo]

    def history(self) -> np.ndarray:
        k = self.count
        recent = min(k, self.block)  # lags 2 .. 1+recent act on inputs k-1, k-2, ...
        near = np.einsum("roi,ri->o", self.near[:recent], self.mu[k - 1::-1][:recent]) if recent else 0.0
        return self.acc[k + 1] + near
