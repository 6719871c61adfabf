"""The EfficientNet-Lite0 port: every packaged weight is used, and the logits equal a second,
functional implementation written straight from the raw state dict."""

from __future__ import annotations

import torch
from torch.nn import functional as F

from perception.affordx.backbone import (LEVEL_CHANNELS, LITE0_STAGES, EfficientNetLite0,
                                         load_pretrained_lite0, packaged_weights_path)


def test_every_packaged_weight_is_used() -> None:
    state = torch.load(packaged_weights_path(), map_location="cpu", weights_only=True)
    model = EfficientNetLite0()
    result = model.load_state_dict(state, strict=False)
    assert not result.missing_keys and not result.unexpected_keys
    assert sum(v.numel() for k, v in state.items() if "num_batches" not in k and "running" not in k) \
        == sum(p.numel() for p in model.parameters())


def _bn(x, state, prefix):
    return F.batch_norm(x, state[prefix + ".running_mean"], state[prefix + ".running_var"],
                        state[prefix + ".weight"], state[prefix + ".bias"], False, 0.0, 1e-3)


def _reference_logits(state: dict, x: torch.Tensor) -> torch.Tensor:
    """Lite0 from the raw dict: the block layout is read off the weight shapes."""
    x = F.relu6(_bn(F.conv2d(x, state["_conv_stem.weight"], stride=2, padding=1), state, "_bn0"))
    strides = [s if i == 0 else 1 for _, s, _, _, n in LITE0_STAGES for i in range(n)]
    for index, stride in enumerate(strides):
        p = f"_blocks.{index}."
        y = x
        if p + "_expand_conv.weight" in state:
            y = F.relu6(_bn(F.conv2d(y, state[p + "_expand_conv.weight"]), state, p + "_bn0"))
        w = state[p + "_depthwise_conv.weight"]
        y = F.relu6(_bn(F.conv2d(y, w, stride=stride, padding=w.shape[-1] // 2, groups=w.shape[0]),
                        state, p + "_bn1"))
        y = _bn(F.conv2d(y, state[p + "_project_conv.weight"]), state, p + "_bn2")
        x = x + y if y.shape == x.shape else y
    x = F.relu6(_bn(F.conv2d(x, state["_conv_head.weight"]), state, "_bn1"))
    return F.linear(x.mean((2, 3)), state["_fc.weight"], state["_fc.bias"])


def test_logits_match_a_functional_reference_and_levels_have_their_strides() -> None:
    state = torch.load(packaged_weights_path(), map_location="cpu", weights_only=True)
    model = load_pretrained_lite0()
    x = EfficientNetLite0.normalize(torch.randint(0, 256, (2, 3, 240, 320), generator=torch.Generator().manual_seed(0)))
    with torch.no_grad():
        torch.testing.assert_close(model(x), _reference_logits(state, x), rtol=1e-4, atol=1e-4)
        features = model.features(x)
    for stride, channels in LEVEL_CHANNELS.items():
        assert features[stride].shape[:2] == (2, channels)
        assert features[stride].shape[-1] == 320 // stride
