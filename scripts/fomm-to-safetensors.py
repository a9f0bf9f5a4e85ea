#!/usr/bin/env python3
"""Convert the kp_detector of a FOMM checkpoint to safetensors for `wakey --detector fomm`.

    pip install torch safetensors
    python3 scripts/fomm-to-safetensors.py mgif-cpk.pth.tar kp.safetensors

The checkpoint (e.g. `mgif-cpk.pth.tar` of "First Order Motion Model for Image Animation",
Siarohin et al. 2019) is a dict whose "kp_detector" entry is the KPDetector's state dict.
Tensor names are kept exactly (`predictor.encoder.down_blocks.0.conv.weight`, ...,
`kp.weight`, `jacobian.weight`, `down.weight`); BatchNorm's `num_batches_tracked`
counters are dropped (inference does not use them) and everything is stored as float32.
The architecture goes into the metadata entry "config" as JSON; it is inferred from the
tensor shapes (block_expansion, max_features, num_blocks, num_kp, single_jacobian_map,
scale_factor from the blur kernel) and the rest defaults to config/mgif-256.yaml
(temperature 0.1, pad 0); override with --config '{"temperature": 0.1}'.
"""

import argparse
import json
import re
import sys


def infer_config(sd):
    """The KPDetector hyper-parameters that the state dict's shapes determine."""
    down = sorted(
        {int(m.group(1)) for k in sd for m in [re.match(r"predictor\.encoder\.down_blocks\.(\d+)\.", k)] if m}
    )
    if not down or "kp.weight" not in sd:
        raise SystemExit("this is not a FOMM kp_detector state dict (no encoder blocks or no kp.weight)")
    num_blocks = len(down)
    widths = [sd[f"predictor.encoder.down_blocks.{i}.conv.weight"].shape[0] for i in range(num_blocks)]
    num_channels = sd["predictor.encoder.down_blocks.0.conv.weight"].shape[1]
    out_filters = sd["kp.weight"].shape[1]
    block_expansion = out_filters - num_channels
    config = {
        "block_expansion": int(block_expansion),
        "max_features": int(max(widths)),
        "num_blocks": num_blocks,
        "num_kp": int(sd["kp.weight"].shape[0]),
        "num_channels": int(num_channels),
        "temperature": 0.1,
        "scale_factor": 1.0,
        "estimate_jacobian": "jacobian.weight" in sd,
        "single_jacobian_map": True,
        "pad": 0,
    }
    if "jacobian.weight" in sd:
        config["single_jacobian_map"] = sd["jacobian.weight"].shape[0] == 4
    if "down.weight" in sd:
        # AntiAliasInterpolation2d: kernel = 2*round(4*sigma)+1 with sigma = (1/scale - 1)/2;
        # the published configs use scale 0.25 (13x13) or 0.5 (5x5).
        size = sd["down.weight"].shape[-1]
        known = {13: 0.25, 5: 0.5, 25: 0.125}
        if size not in known:
            raise SystemExit(f"unexpected blur kernel size {size}; pass --config '{{\"scale_factor\": ...}}'")
        config["scale_factor"] = known[size]
    return config


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", help="FOMM checkpoint, e.g. mgif-cpk.pth.tar")
    ap.add_argument("output", help="where to write the safetensors file")
    ap.add_argument("--config", default="{}", help="JSON overriding inferred hyper-parameters")
    args = ap.parse_args(argv)

    import torch
    from safetensors.torch import save_file

    try:
        ckpt = torch.load(args.checkpoint, map_location="cpu", weights_only=True)
    except TypeError:  # torch < 1.13 has no weights_only
        ckpt = torch.load(args.checkpoint, map_location="cpu")
    sd = ckpt.get("kp_detector", ckpt) if isinstance(ckpt, dict) else None
    if not isinstance(sd, dict):
        raise SystemExit("the checkpoint has no 'kp_detector' state dict")
    # Checkpoints saved from nn.DataParallel prefix every name with "module.".
    sd = {(k[len("module."):] if k.startswith("module.") else k): v for k, v in sd.items()}
    sd = {k: v for k, v in sd.items() if torch.is_tensor(v) and not k.endswith("num_batches_tracked")}

    config = infer_config(sd)
    config.update(json.loads(args.config))
    tensors = {k: v.detach().to(torch.float32).contiguous() for k, v in sd.items()}
    save_file(tensors, args.output, metadata={"config": json.dumps(config), "source": "FOMM kp_detector"})
    print(f"wrote {args.output}: {len(tensors)} tensors, config {json.dumps(config)}", file=sys.stderr)


if __name__ == "__main__":
    main()
