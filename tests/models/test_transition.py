import pytest
import torch

from cosmo.models.transition import TransitionConfig, TransitionModel


@pytest.mark.slow
def test_shapes_and_outputs():
    m = TransitionModel()
    out = m(torch.randn(2, 63, 5), torch.randn(2, 63, 5), 40)
    assert out["states"].shape == (2, 63, 40) and out["coefficients"].shape == (2, 40)
    assert set(out) == {"states", "forward", "backward", "coefficients"}


@pytest.mark.slow
def test_p_hat_and_coefficient_formulas():
    m = TransitionModel(TransitionConfig(coefficient="convex"))
    p = m.p_hat(4)
    torch.testing.assert_close(p, torch.tensor([0.8, 0.6, 0.4, 0.2]))
    f = torch.randn(3, 256, 4)
    c = m.coefficients(f, f.flip(0))
    learned = torch.sigmoid(m.composer(torch.cat([f, f.flip(0)], 1)))[:, 0]
    torch.testing.assert_close(c, 0.9 * p[None] + 0.1 * learned)
    assert torch.all((c > 0) & (c < 1))
    paper = TransitionModel(TransitionConfig(coefficient="paper"))
    torch.testing.assert_close(paper.p_hat(4), torch.tensor([0.6, 0.2, -0.2, -0.6]))
    cp = paper.coefficients(f, f)
    assert cp.min() < 0, "the paper's formula leaves [0, 1]"
    with pytest.raises(ValueError, match="coefficient must be one of"):
        TransitionConfig(coefficient="cubic")


@pytest.mark.slow
def test_forward_prediction_is_causal_and_goal_switch_works():
    torch.manual_seed(0)
    before = torch.randn(1, 63, 5)
    m = TransitionModel(TransitionConfig(use_goal=False, bidirectional=False))
    a = m(before, torch.randn(1, 63, 5), 10)["states"]
    b = m(before, torch.randn(1, 63, 5), 10)["states"]
    torch.testing.assert_close(a, b)  # Baseline1 ignores the goal
    g = TransitionModel(TransitionConfig(use_goal=True, bidirectional=False))
    assert not torch.allclose(g(before, torch.randn(1, 63, 5), 10)["states"], g(before, torch.randn(1, 63, 5), 10)["states"])


@pytest.mark.slow
def test_backward_rollout_runs_the_reverse_way():
    """The backward frame next to the after-context is one predictor step from the
    reversed after-context, with the reversed before-context as its goal."""
    torch.manual_seed(0)
    m = TransitionModel()
    before, after = torch.randn(1, 63, 5), torch.randn(1, 63, 5)
    out = m(before, after, 20)["backward"]
    step = m.backward_predictor(m.encoder(after).flip(-1), m.encoder(before).flip(-1))
    torch.testing.assert_close(out[..., -1], m.decoder(step[..., None])[..., 0])


def test_state_lift_is_per_frame():
    m = TransitionModel()
    x = torch.randn(1, 63, 7, requires_grad=True)
    m.encoder(x)[0, :, 3].sum().backward()
    touched = torch.nonzero(x.grad.abs().sum(dim=1)[0]).flatten().tolist()
    assert touched == [3]
