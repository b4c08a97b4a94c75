"""Eq. 18's history sum literally, every lag each step: O(N) per step, the reference the fast
histories are checked against (stepper.solve.history)."""
from stepper.solve.history.partitioned import PartitionedHistory


def DirectHistory(H, capacity: int) -> PartitionedHistory:
    """Reference implementation: the literal sum, O(N) per step (every lag summed directly)."""
    return PartitionedHistory(H, capacity, block=max(H.shape[2] - 2, 1))
