"""Eq. 18's history sum by partitioned FFT convolution of the IRF (stepper.solve.history): exact to
round-off, O(N log N) work, the IRF read from the body file segment by segment."""
import numpy as np
import scipy.fft

from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec


@kernel
def near_history_into(window, mu, far, k, out):
    """The history after k inputs, into out: the far part far[k + 1] plus lags 2 .. 1 + B summed
    directly, as one product of ``window`` (n_out, B n_in: lag B + 1 - s acting on input
    k - B + s, for s = 0 .. B - 1) with the last B inputs, which lie contiguous in mu."""
    B, n_in = window.shape[1] // mu.shape[1], mu.shape[1]
    if k >= B:
        matvec(window, mu[k - B:k].ravel(), out)
    else:  # the first B steps: fewer inputs
        matvec(window[:, (B - k) * n_in:], mu[:k].ravel(), out)
    for i in range(out.size):
        out[i] = far[k + 1, i] + out[i]


@kernel
def near_history(window, mu, far, k):
    out = np.empty(window.shape[0])
    near_history_into(window, mu, far, k, out)
    return out


def near_block(n_out: int, n_in: int) -> int:
    """Lags summed directly each step: enough for a few thousand multiply-adds, so that a small
    (reduced) IRF returns to the FFT blocks (Python) every 64-256 steps, not every 16."""
    return int(np.clip(2 ** np.round(np.log2(4096 / (n_out * n_in))), 16, 256))


class PartitionedHistory:
    """Same sum as DirectHistory, by partitioned FFT convolution.

    ``H`` may be a StoredIRF (stepper.io.body_file), read in slabs of input columns and never
    held whole. The kernel spectrum of a segment that the run uses more than once is kept, the
    shortest (most used) first, while the kept spectra fit ``keep_bytes`` (default: the size of
    the IRF the run convolves, n_out x n_in x capacity doubles); the others are transformed from H
    at each use (the longest segment is used once). The paper beam over 0.8 s (123 x 123 x 8001
    samples, 0.97 GB) keeps 0.5 GB of the 1.94 GB that all spectra would take.
    """

    # a segment is transformed in slabs of input columns of at most this size: below glibc's
    # largest mmap threshold (32 MiB), freed slabs are reused instead of mapped afresh (3 s/GiB
    # of page faults in this VM); 128 MiB slabs made the paper beam's ibs 8.3 -> 10 s
    SLAB_BYTES = 2**24
    READ_BYTES = 2**28  # and read from H in blocks of input columns of at most this size

    def __init__(self, H, capacity: int, block: int | None = None, keep_bytes: int | None = None):
        n_out, n_in, n_t = H.shape
        block = near_block(n_out, n_in) if block is None else block
        keep_bytes = n_out * n_in * capacity * 8 if keep_bytes is None else keep_bytes
        self.H, self.block, self.count, self._buffer = H, block, 0, np.empty(0)
        self.mu = np.zeros((capacity, n_in))
        self.acc = np.zeros((capacity + 2, n_out))  # far-field contributions per output index
        near = np.asarray(H[:, :, 2:2 + block])  # lags 2 .. 1 + B
        if near.shape[2] < block:  # an IRF shorter than the block: its missing lags are zero
            near = np.concatenate([near, np.zeros((n_out, n_in, block - near.shape[2]))], axis=2)
        self.window = np.ascontiguousarray(near[:, :, ::-1].transpose(0, 2, 1)).reshape(n_out, block * n_in)
        self.segments = []  # (length L, first lag, kernel spectrum (L+1, o, i) or None: transform at use)
        L, first, kept = block, 2 + block, 0
        while first < min(n_t, capacity + 2):
            spectrum, size = None, (L + 1) * n_out * n_in * 16
            uses = sum(1 for end in range(L, capacity + 1, L) if end - L + first < capacity + 2)
            if uses > 1 and kept + size <= keep_bytes:
                spectrum, kept = np.empty((L + 1, n_out, n_in), complex), kept + size
                for columns, part in self._spectrum_slabs(L, first):
                    spectrum[:, :, columns] = part
            self.segments.append((L, first, spectrum))
            first += L
            L *= 2

    def _spectrum_slabs(self, L, first):
        """The kernel spectrum of lags [first, first + L), zero-padded to 2L, by frequency:
        (input columns, (L+1, o, columns)) slab by slab. H is read in blocks of input columns of
        at most READ_BYTES (a stored IRF is chunked by blocks of inputs, stepper.io.h5io) into one
        buffer kept for the run, each transformed in slabs of spectra of at most SLAB_BYTES."""
        n_out, n_in = self.H.shape[:2]
        width = max(1, self.SLAB_BYTES // (16 * n_out * (L + 1)))
        block = width * max(1, self.READ_BYTES // (8 * n_out * L * width))
        for b0 in range(0, n_in, block):
            columns, lags = slice(b0, min(b0 + block, n_in)), slice(first, min(first + L, self.H.shape[2]))
            H = self._read(columns, lags)
            for i0 in range(0, H.shape[1], width):
                # transform along H's contiguous time axis, then order by frequency
                part = scipy.fft.rfft(H[:, i0:i0 + width], n=2 * L, axis=-1, workers=-1)
                yield slice(b0 + i0, b0 + i0 + part.shape[1]), np.moveaxis(part, 2, 0)

    def _read(self, columns: slice, lags: slice) -> np.ndarray:
        """H[:, columns, lags], read into the run's buffer (a fresh array per block would pay
        its page faults at every read: 3 s/GiB in this VM)."""
        shape = (self.H.shape[0], columns.stop - columns.start, lags.stop - lags.start)
        size = shape[0] * shape[1] * shape[2]
        if self._buffer.size < size:
            self._buffer = np.empty(size)
        out = self._buffer[:size].reshape(shape)
        if isinstance(self.H, np.ndarray):
            out[...] = self.H[:, columns, lags]
            return out
        return self.H.read_into(out, columns, lags)

    def push(self, mu: np.ndarray) -> None:
        self.mu[self.count] = mu
        self.count += 1
        self.far_update()

    def far_update(self) -> None:
        """Add the far contributions of the input blocks that the last push completed."""
        for L, first, spectrum in self.segments:
            if self.count % L:
                continue
            start = self.count - L  # the input block [start, count) just completed
            lo = start + first
            hi = min(lo + 2 * L - 1, self.acc.shape[0])
            if hi <= lo:
                continue
            u = np.fft.rfft(self.mu[start:self.count], n=2 * L, axis=0)[:, :, None]  # (L+1, i, 1)
            slabs = [(slice(None), spectrum)] if spectrum is not None else self._spectrum_slabs(L, first)
            y = sum(np.matmul(part, u[:, columns])[:, :, 0] for columns, part in slabs)
            self.acc[lo:hi] += np.fft.irfft(y, n=2 * L, axis=0)[: hi - lo]

    def history(self) -> np.ndarray:
        return near_history(self.window, self.mu, self.acc, self.count)
