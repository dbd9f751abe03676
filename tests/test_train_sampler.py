"""EpochSampler: reproducible shuffles, disjoint shards per process, exact mid-epoch skips."""

from training.loops.sampler import EpochSampler


def test_processes_get_disjoint_draws_of_the_epoch():
    shards = [EpochSampler(20, batch_size=3, seed=1, rank=r, world_size=2) for r in range(2)]
    for s in shards:
        s.set_epoch(2)
    a, b = (list(s) for s in shards)
    assert shards[0].steps_per_epoch == 3 and len(a) == len(b) == 9
    assert not set(a) & set(b)
    assert all(40 <= d < 60 for d in a + b)  # epoch 2 uses draws 40..59


def test_skipping_batches_resumes_the_same_order():
    sampler = EpochSampler(12, batch_size=2, seed=5)
    sampler.set_epoch(1)
    full = list(sampler)
    sampler.set_epoch(1, skip_batches=2)
    assert list(sampler) == full[4:] and len(sampler) == len(full) - 4


def test_epochs_shuffle_differently_and_reproducibly():
    sampler = EpochSampler(10, batch_size=5, seed=0)
    orders = []
    for epoch in (0, 1, 0):
        sampler.set_epoch(epoch)
        orders.append([d - 10 * epoch for d in sampler])
    assert orders[0] == orders[2] and orders[0] != orders[1]
    assert sorted(orders[0]) == list(range(10))
