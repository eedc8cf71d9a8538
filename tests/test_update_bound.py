"""benchmarks/update_bound.py: the recorder sees every matrix product, forward and backward, and the
replay runs each on tensors of the recorded shapes and strides."""

from __future__ import annotations

import math

import pytest
import torch


@pytest.fixture(scope="module")
def bound(load_benchmark):
    return load_benchmark("update_bound")


def test_a_linear_layers_forward_and_backward_are_three_products(bound):
    layer = torch.nn.Linear(4, 3)
    x = torch.randn(5, 4, requires_grad=True)
    recorder = bound.MatmulRecorder()
    with recorder:
        layer(x).sum().backward()
    names = sorted(name for (name, _, _), count in recorder.calls.items() for _ in range(count))
    # forward: addmm(b, x, W^T); backward: dx = g W, dW = g^T x (two mm); db is a sum, not a product
    assert names == ["addmm.default", "mm.default", "mm.default"]
    (forward,) = [sig for sig in recorder.calls if sig[0] == "addmm.default"]
    shapes = [shape for shape, _, _ in forward[1]]
    assert shapes == [(3,), (5, 4), (4, 3)]
    assert forward[1][2][1] == (1, 4)  # W^T is a transposed view: its strides are recorded, not copied


def test_products_with_other_shapes_or_strides_are_counted_apart(bound):
    a, b = torch.randn(6, 4), torch.randn(4, 5)
    recorder = bound.MatmulRecorder()
    with recorder:
        for _ in range(3):
            a @ b
        a @ torch.randn(5, 4).T  # same shapes, transposed strides
        torch.randn(2, 6, 4) @ torch.randn(2, 4, 5)  # a batched product
        a + 1.0  # not a product
    assert sorted(recorder.calls.values()) == [1, 1, 3]
    assert {sig[0] for sig in recorder.calls} == {"mm.default", "bmm.default"}


def test_replay_runs_the_recorded_product(bound):
    recorder = bound.MatmulRecorder()
    with recorder:
        torch.baddbmm(torch.randn(7), torch.randn(3, 2, 5), torch.randn(3, 5, 7).transpose(1, 2).transpose(1, 2))
        torch.mm(torch.randn(6, 4), torch.randn(5, 4).T)
    for signature in recorder.calls:
        seconds = bound.replay_seconds(signature, repeats=2)
        assert 0.0 < seconds < 1.0 and math.isfinite(seconds)


def test_a_profiles_operator_seconds_sum_to_its_whole_and_name_the_products(bound):
    layer = torch.nn.Linear(64, 32)
    x = torch.randn(128, 64, requires_grad=True)
    with bound.profile(activities=[bound.ProfilerActivity.CPU]) as prof:
        torch.nn.functional.silu(layer(x)).sum().backward()
    rows = bound.self_cpu_seconds(prof.key_averages())
    seconds = [s for _, s in rows]
    assert seconds == sorted(seconds, reverse=True) and min(seconds) > 0
    assert sum(seconds) == pytest.approx(prof.key_averages().self_cpu_time_total / 1e6)
    names = {name for name, _ in rows}
    assert {"aten::addmm", "aten::mm"} <= names & bound.PROFILED_MATMULS  # forward addmm, backward mm
    assert "aten::silu" in names and "aten::silu" not in bound.PROFILED_MATMULS
