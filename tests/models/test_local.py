import numpy as np
import pytest
import torch

from cosmo.models.local import LocalComposer, LocalConfig


@pytest.fixture
def net():
    torch.manual_seed(0)
    return LocalComposer(LocalConfig())


@pytest.mark.slow
def test_shapes_and_style_simplex(net):
    x, aux = torch.randn(3, 63, 120), torch.randn(3, 8, 120)
    assert net(x, aux).shape == (3, 63, 120)
    a = net.style_coefficients(x)
    assert a.shape == (3, 16)
    torch.testing.assert_close(a.sum(-1), torch.ones(3))
    assert net.style_feature(a).shape == (3, 64)
    assert net.content(x, aux).shape == (3, 5 + 8, 120)


def test_style_sees_the_whole_window(net):
    x = torch.randn(1, 63, 120, requires_grad=True)
    net.style_feature(net.style_coefficients(x)).sum().backward()
    per_frame = x.grad.abs().sum(dim=1)[0]
    assert torch.all(per_frame > 0), "every frame of the window must reach the style feature"


@pytest.mark.slow
def test_content_path_receptive_field_is_nine_frames(net):
    """With the style held fixed, output frame t depends on input frames t-4..t+4 only
    (content kernel 3 + three decoder kernels of 3)."""
    x = torch.randn(1, 63, 120, requires_grad=True)
    aux = torch.randn(1, 8, 120)
    f_s = net.style_feature(net.style_coefficients(x.detach()))
    out = net.decode(net.content(x, aux), f_s)
    out[0, :, 60].sum().backward()
    touched = torch.nonzero(x.grad.abs().sum(dim=1)[0]).flatten()
    assert touched.min() >= 56 and touched.max() <= 64
    assert touched.min() == 56 and touched.max() == 64


@pytest.mark.slow
def test_transfer_takes_style_from_the_second_window(net):
    a, b = torch.randn(1, 63, 120), torch.randn(1, 63, 120)
    aux = torch.randn(1, 8, 120)
    own = net(a, aux)
    moved = net.transfer(a, aux, b)
    assert not torch.allclose(own, moved)
    torch.testing.assert_close(net.transfer(a, aux, a), own)
    coeffs = net.style_coefficients(b)
    torch.testing.assert_close(net.with_coefficients(a, aux, coeffs), moved)


def test_sampled_and_interpolated_styles_stay_on_the_simplex(net):
    rng = np.random.default_rng(0)
    s = net.sample_coefficients(5, rng)
    assert s.shape == (5, 16) and torch.all(s >= 0)
    torch.testing.assert_close(s.sum(-1), torch.ones(5, dtype=s.dtype))
    mid = LocalComposer.interpolate_coefficients(s[0], s[1], 0.25)
    torch.testing.assert_close(mid.sum(), torch.tensor(1.0, dtype=s.dtype))
    assert not torch.allclose(s[0], s[1])


def test_content_encoder_alone_sees_three_frames(net):
    x = torch.randn(1, 63, 120, requires_grad=True)
    net.content(x, torch.zeros(1, 8, 120))[0, :5, 30].sum().backward()
    touched = torch.nonzero(x.grad.abs().sum(dim=1)[0]).flatten().tolist()
    assert set(touched) <= {29, 30, 31} and len(touched) >= 1
