#!/usr/bin/python3
"""Trains simslam's monocular depth network on simslam's own renders and
exports it to ONNX for `simslam slam --depth mono` (docs/depth.md).

Runs with Debian's python3-torch (/usr/bin/python3), on the CPU. Steps:
generate the training and held-out sequences with `simslam generate`
(skipped when a sequence is already complete), train a FastDepth-like
network, score it on the held-out seeds, export to ONNX, check that
OpenCV's dnn gives torch's output, write the model and the C++ test
fixtures. `make train-depth` runs it with the shipped model's settings.

The network predicts focal-normalised log depth: for an input image whose
focal length is f_in pixels (at the network's input size), the output is
y = ln(depth_z * ref_focal / f_in), so a camera with another focal length
(or another resolution) gets depth_z = exp(y) * f_in / ref_focal.
"""

import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

# Network input (width, height): 4:3 like both shipped cameras, divisible by
# the encoder's stride 16; 192x144 costs 2.25x the training time per step.
INPUT_W, INPUT_H = 128, 96
# Focal length (px at the input size) the normalised output refers to: about
# the middle of the training cameras' (64 .. 140 px after resizing and crops).
REF_FOCAL = 96.0
# GT depth beyond this is not trained on (indoor scenes; the eval's cap).
MAX_DEPTH_M = 10.0
MIN_DEPTH_M = 0.05
# What the C++ side checks before it trusts the model's output.
PREPROCESS = "rgb/255-0.5"
OUTPUT_KIND = "ln(depth_z*ref_focal/f_in)"
# cv2.dnn must reproduce torch within this before the model is written.
PARITY_TOLERANCE = 1e-4


def parse_range(text):
    """'A:B' -> range(A, B); '' -> empty."""
    if not text:
        return range(0)
    a, b = text.split(":")
    return range(int(a), int(b))


# ---------------------------------------------------------------- data


def sequence_config(seed, width, height):
    """The generate config of one seed: scene type, furniture, textures,
    camera height and field of view all vary with the seed, so a range of
    seeds covers apartments and offices, plain and rich textures, robot and
    hand-held heights, both shipped fields of view."""
    layout = "office" if seed % 3 == 2 else "apartment"
    rooms = 6 if layout == "office" else 3 + seed % 3
    area = 100 if layout == "office" else 35 + 10 * (seed % 3)
    texture = ["mixed", "rich", "plain", "mixed"][seed % 4]
    density = 0.3 + 0.1 * (seed % 6)
    height_m = [1.4, 0.5, 1.1, 1.6][(seed // 2) % 4]
    # hfov 90 (the 320x240 camera) or about 63 degrees (fx = 0.82 w, the
    # demo's and close to TUM fr1's 640x480).
    camera = "hfov_deg: 90" if seed % 2 == 0 else f"fx: {0.8203 * width:.2f}"
    noise = "sensor: {rgb: {noise: {shot_gain: 0.002, read_variance: 0.00004}}}\n" if seed % 2 == 1 else ""
    return (
        f"scene: {{type: procedural, layout: {layout}, num_rooms: {rooms}, total_area: {area}, "
        f"furniture_density: {density:.1f}, texture_set: {texture}, seed: {seed}}}\n"
        # 2 Hz: frames 20+ cm apart, so a few dozen per seed are not near copies.
        f"trajectory: {{type: tour, rate_hz: 2, max_speed: 0.5, camera_height: {height_m}, "
        f"motion: {{model: handheld}}, tour: {{max_rooms: 3}}}}\n"
        f"camera: {{width: {width}, height: {height}, {camera}}}\n"
        f"renderer: {{preset: fast}}\n"
        f"{noise}"
        f"output: {{range: false}}\n"
        f"seed: {seed}\n")


def generate(simslam, data_dir, seeds, frames, width, height):
    """Renders the sequences that are not complete yet (manifest.json is
    written last); returns the folders of those that exist. A folder is
    named by its config's hash, so a changed mix renders anew."""
    os.makedirs(data_dir, exist_ok=True)
    folders = []
    for seed in seeds:
        text = sequence_config(seed, width, height)
        digest = hashlib.sha256(text.encode()).hexdigest()[:8]
        out = os.path.join(data_dir, f"seed_{seed}_{width}x{height}_{frames}_{digest}")
        folders.append(out)
        if os.path.exists(os.path.join(out, "manifest.json")):
            continue
        config = out + ".yaml"
        with open(config, "w") as f:
            f.write(text)
        # Status 2 is a scene the tour cannot be planned through (a blocked
        # door): that seed is skipped, the run goes on with the others.
        r = subprocess.run([simslam, "generate", config, "--out", out, "--frames", str(frames), "-q", "--force"],
                           stdout=subprocess.DEVNULL)
        if r.returncode == 2:
            print(f"train_depth: seed {seed} skipped (generate refused its config)", flush=True)
            folders.pop()
        elif r.returncode != 0:
            sys.exit(f"train_depth: simslam generate failed on seed {seed} (status {r.returncode})")
    return folders


def read_calibration(seq):
    text = open(os.path.join(seq, "calibration.yaml")).read()
    get = lambda key: float(re.search(rf"^{key}:\s*([-0-9.eE+]+)", text, re.M).group(1))
    return get("fx"), get("fy"), get("depth_scale")


def load_sequences(folders):
    """All frames of the folders: RGB uint8 HxWx3 (RGB order), depth_z float16
    metres, and (fx, fy) per frame."""
    rgbs, depths, focals = [], [], []
    for seq in folders:
        fx, fy, scale = read_calibration(seq)
        for line in open(os.path.join(seq, "associations.txt")):
            if line.startswith("#") or not line.strip():
                continue
            _, rgb_name, _, depth_name = line.split()
            rgb = cv2.imread(os.path.join(seq, rgb_name), cv2.IMREAD_COLOR)[:, :, ::-1]
            depth = cv2.imread(os.path.join(seq, depth_name), cv2.IMREAD_UNCHANGED).astype(np.float32) / scale
            rgbs.append(np.ascontiguousarray(rgb))
            depths.append(depth.astype(np.float16))
            focals.append((fx, fy))
    return rgbs, depths, np.array(focals, np.float32)


def to_input(rgb, depth, fx, fy, crop=None, flip=False):
    """Crop (x, y, w, h), resize to the network's input, flip; returns the
    RGB, depth and the focal length (px) at the input size."""
    h, w = rgb.shape[:2]
    x0, y0, cw, ch = crop if crop else (0, 0, w, h)
    rgb = cv2.resize(rgb[y0:y0 + ch, x0:x0 + cw], (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA)
    # Nearest for depth: averaging across an edge invents depths nobody saw.
    depth = cv2.resize(depth[y0:y0 + ch, x0:x0 + cw].astype(np.float32), (INPUT_W, INPUT_H),
                       interpolation=cv2.INTER_NEAREST)
    if flip:
        rgb, depth = rgb[:, ::-1], depth[:, ::-1]
    f_in = math.sqrt(fx * INPUT_W / cw * fy * INPUT_H / ch)
    return np.ascontiguousarray(rgb), np.ascontiguousarray(depth), f_in


def preprocess(rgb_u8):
    """uint8 HxWx3 RGB -> float32 1x3xHxW, the PREPROCESS rule."""
    return (rgb_u8.astype(np.float32) / 255.0 - 0.5).transpose(2, 0, 1)[None].copy()


def make_batch(data, indices, rng, augment):
    rgbs, depths, focals = data
    xs, targets = [], []
    for i in indices:
        rgb, depth = rgbs[i], depths[i]
        h, w = rgb.shape[:2]
        crop, flip = None, False
        if augment:
            # A crop of 75-100 % of the frame zooms the camera: focal lengths
            # up to 1.33x the rendered ones, so the focal normalisation is
            # learnt over a range, not from two cameras.
            s = rng.uniform(0.75, 1.0)
            cw, ch = int(round(w * s)), int(round(h * s))
            crop = (int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1)), cw, ch)
            flip = bool(rng.random() < 0.5)
        rgb_in, depth_in, f_in = to_input(rgb, depth, focals[i][0], focals[i][1], crop, flip)
        xs.append(preprocess(rgb_in)[0])
        valid = (depth_in > MIN_DEPTH_M) & (depth_in < MAX_DEPTH_M)
        target = np.where(valid, np.log(np.maximum(depth_in, MIN_DEPTH_M) * REF_FOCAL / f_in), np.nan)
        targets.append(target[None].astype(np.float32))
    x = torch.from_numpy(np.stack(xs))
    if augment:
        # Colour jitter (brightness, contrast, per-channel gain, gamma) and
        # pixel noise on [0, 1] RGB, the RGB sensor model's range of looks.
        n = x.shape[0]
        u = torch.from_numpy(rng.uniform(size=(n, 6)).astype(np.float32))
        img = (x + 0.5).clamp(0, 1)
        img = img ** (0.8 + 0.4 * u[:, 0]).view(n, 1, 1, 1)
        gain = (0.7 + 0.6 * u[:, 1]).view(n, 1, 1, 1) * (0.9 + 0.2 * u[:, 2:5]).view(n, 3, 1, 1)
        mean = img.mean(dim=(1, 2, 3), keepdim=True)
        contrast = (0.7 + 0.6 * u[:, 5]).view(n, 1, 1, 1)
        img = (mean + (img * gain - mean) * contrast)
        sigma = torch.from_numpy(rng.uniform(0, 0.02, size=(n, 1, 1, 1)).astype(np.float32))
        img = img + sigma * torch.from_numpy(rng.standard_normal(img.shape).astype(np.float32))
        x = img.clamp(0, 1) - 0.5
    return x, torch.from_numpy(np.stack(targets))


# ---------------------------------------------------------------- network


def conv_bn(cin, cout, k, stride=1, groups=1):
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, groups=groups, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def dw_sep(cin, cout, stride=1, k=3):
    """MobileNet's depthwise-separable block: k x k depthwise + 1x1 pointwise."""
    return nn.Sequential(conv_bn(cin, cin, k, stride, groups=cin), conv_bn(cin, cout, 1))


class FastDepthSim(nn.Module):
    """FastDepth (Wofk et al. 2019) sized for 2 CPU cores: MobileNet's
    encoder at full width to stride 16, a decoder of 5x5 depthwise-separable
    blocks with nearest upsampling and additive skips from the encoder."""

    def __init__(self):
        super().__init__()
        self.enc2 = nn.Sequential(conv_bn(3, 32, 3, 2), dw_sep(32, 64))                       # /2, 64
        self.enc4 = nn.Sequential(dw_sep(64, 128, 2), dw_sep(128, 128))                      # /4, 128
        self.enc8 = nn.Sequential(dw_sep(128, 256, 2), dw_sep(256, 256))                     # /8, 256
        self.enc16 = nn.Sequential(dw_sep(256, 512, 2), *[dw_sep(512, 512) for _ in range(4)])  # /16
        self.dec8 = dw_sep(512, 256, k=5)
        self.dec4 = dw_sep(256, 128, k=5)
        self.dec2 = dw_sep(128, 64, k=5)
        self.dec1 = dw_sep(64, 32, k=5)
        self.head = nn.Sequential(dw_sep(32, 32), nn.Conv2d(32, 1, 1))

    def forward(self, x):
        up = lambda t: F.interpolate(t, scale_factor=2.0, mode="nearest")
        s2 = self.enc2(x)
        s4 = self.enc4(s2)
        s8 = self.enc8(s4)
        y = self.enc16(s8)
        y = up(self.dec8(y)) + s8
        y = up(self.dec4(y)) + s4
        y = up(self.dec2(y)) + s2
        y = up(self.dec1(y))
        return self.head(y)


def depth_loss(pred, target):
    """L1 on log depth + scale-invariant term (Eigen et al.) + multi-scale
    gradient matching of the log error (MiDaS), over valid pixels."""
    valid = torch.isfinite(target)
    err = torch.where(valid, pred - torch.nan_to_num(target), torch.zeros_like(pred))
    m = valid.float()
    n = m.sum(dim=(1, 2, 3)).clamp(min=1)
    l1 = (err.abs().sum(dim=(1, 2, 3)) / n).mean()
    mean_e = err.sum(dim=(1, 2, 3)) / n
    si = ((err ** 2).sum(dim=(1, 2, 3)) / n - 0.85 * mean_e ** 2).clamp(min=1e-8).sqrt().mean()
    grad = 0.0
    e, mk = err, m
    for _ in range(4):
        gx = (e[..., :, 1:] - e[..., :, :-1]).abs() * mk[..., :, 1:] * mk[..., :, :-1]
        gy = (e[..., 1:, :] - e[..., :-1, :]).abs() * mk[..., 1:, :] * mk[..., :-1, :]
        grad = grad + (gx.sum() + gy.sum()) / mk.sum().clamp(min=1)
        e = F.avg_pool2d(e * mk, 2) / F.avg_pool2d(mk, 2).clamp(min=1e-6)
        mk = (F.avg_pool2d(mk, 2) > 0.99).float()
        e = e * mk
    return l1 + si + 0.5 * grad


# ---------------------------------------------------------------- eval


def predict_depth(model, rgb, fx, fy):
    """Full-resolution metric depth_z of one frame, as the C++ provider
    computes it without refinement: log output resized, then rescaled."""
    h, w = rgb.shape[:2]
    rgb_in, _, f_in = to_input(rgb, np.zeros((h, w), np.float32), fx, fy)
    with torch.no_grad():
        y = model(torch.from_numpy(preprocess(rgb_in)))[0, 0].numpy()
    y = cv2.resize(y, (w, h), interpolation=cv2.INTER_LINEAR)
    return np.exp(y) * f_in / REF_FOCAL


def depth_metrics(model, data):
    """AbsRel, RMSE and delta1 over the valid GT pixels of every frame
    (METRICS.md's definitions; `simslam eval depth` is the reference)."""
    rgbs, depths, focals = data
    abs_rel = sq = d1 = n = 0.0
    for rgb, depth, (fx, fy) in zip(rgbs, depths, focals):
        gt = depth.astype(np.float32)
        valid = (gt > 0) & (gt <= MAX_DEPTH_M)
        est = predict_depth(model, rgb, fx, fy)[valid]
        gt = gt[valid]
        abs_rel += float(np.sum(np.abs(est - gt) / gt))
        sq += float(np.sum((est - gt) ** 2))
        d1 += float(np.sum(np.maximum(est / gt, gt / est) < 1.25))
        n += gt.size
    n = max(n, 1)
    return {"abs_rel": abs_rel / n, "rmse": math.sqrt(sq / n), "delta1": d1 / n, "frames": len(rgbs)}


# ---------------------------------------------------------------- export


def export(model, path, fixtures_dir, sample_rgb, meta):
    """ONNX (opset 11, fixed shapes) with simslam's metadata; written only
    after cv2.dnn reproduces torch on a real frame."""
    import onnx
    model.eval()
    tmp = path + ".tmp.onnx"
    dummy = torch.zeros(1, 3, INPUT_H, INPUT_W)
    torch.onnx.export(model, dummy, tmp, opset_version=11, input_names=["rgb"], output_names=["log_depth"],
                      do_constant_folding=True)
    m = onnx.load(tmp)
    for key, value in meta.items():
        entry = m.metadata_props.add()
        entry.key, entry.value = key, str(value)
    onnx.checker.check_model(m)
    onnx.save(m, tmp)

    blob = preprocess(sample_rgb)
    with torch.no_grad():
        expected = model(torch.from_numpy(blob)).numpy()
    net = cv2.dnn.readNetFromONNX(tmp)
    net.setInput(blob)
    got = net.forward()
    diff = float(np.max(np.abs(got - expected)))
    if got.shape != expected.shape or not diff < PARITY_TOLERANCE:
        os.remove(tmp)
        sys.exit(f"train_depth: cv2.dnn output differs from torch's by {diff:g} (shape {got.shape}); "
                 f"model not written")
    os.replace(tmp, path)
    print(f"train_depth: wrote {path} ({os.path.getsize(path) / 1e6:.2f} MB), cv2.dnn vs torch max diff {diff:.2e}")
    if fixtures_dir:
        os.makedirs(fixtures_dir, exist_ok=True)
        cv2.imwrite(os.path.join(fixtures_dir, "parity_rgb.png"), sample_rgb[:, :, ::-1])
        expected.astype("<f4").tofile(os.path.join(fixtures_dir, "parity_output.bin"))
        # A model the mono provider must refuse: one input channel (grey).
        bad = nn.Sequential(nn.Conv2d(1, 1, 3, padding=1))
        torch.onnx.export(bad, torch.zeros(1, 1, INPUT_H, INPUT_W),
                          os.path.join(fixtures_dir, "wrong_input_shape.onnx"), opset_version=11)


# ---------------------------------------------------------------- main


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--simslam", default="build/bin/simslam", help="the simslam binary that renders the data")
    p.add_argument("--data", default="/tmp/simslam_depth_data", help="folder for the generated sequences")
    p.add_argument("--out", default="depth/models/fastdepth_sim.onnx", help="ONNX model to write")
    p.add_argument("--fixtures", default="", help="write the C++ test fixtures (parity input/output) here")
    p.add_argument("--report", default="", help="write training and held-out figures as JSON here")
    p.add_argument("--train-seeds", default="1000:1144", help="A:B, scene/trajectory seeds trained on")
    p.add_argument("--heldout-seeds", default="5000:5006", help="A:B, disjoint seeds scored after training")
    p.add_argument("--frames", type=int, default=50, help="frames rendered per training seed")
    p.add_argument("--heldout-frames", type=int, default=30, help="frames rendered per held-out seed")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--epochs", type=int, default=13)
    p.add_argument("--max-iters", type=int, default=0, help="stop after this many iterations (0 = all epochs)")
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint", default="",
                   help="save the training state here after every epoch; a run given an existing one resumes it")
    a = p.parse_args()

    torch.set_num_threads(a.threads)
    cv2.setNumThreads(1)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    train_seeds, heldout_seeds = parse_range(a.train_seeds), parse_range(a.heldout_seeds)
    if set(train_seeds) & set(heldout_seeds):
        sys.exit("train_depth: training and held-out seeds overlap")

    t0 = time.time()
    train_dirs = generate(a.simslam, a.data, train_seeds, a.frames, a.width, a.height)
    heldout_dirs = generate(a.simslam, a.data, heldout_seeds, a.heldout_frames, a.width, a.height)
    t_data = time.time() - t0
    train = load_sequences(train_dirs)
    heldout = load_sequences(heldout_dirs) if heldout_dirs else None
    n = len(train[0])
    print(f"train_depth: {n} training frames from {len(train_dirs)} seeds, "
          f"{len(heldout[0]) if heldout else 0} held-out; data {t_data:.0f} s", flush=True)

    model = FastDepthSim()
    # Start the output at the mean log target: the first steps then shape
    # depth instead of finding its scale.
    _, t = make_batch(train, range(min(n, 64)), rng, False)
    with torch.no_grad():
        model.head[-1].bias.fill_(float(np.nanmean(t.numpy())))
    steps_per_epoch = max(1, n // a.batch)
    total = steps_per_epoch * a.epochs if a.max_iters == 0 else a.max_iters
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=total, pct_start=0.1)
    t1 = time.time()
    step = 0
    if a.checkpoint and os.path.exists(a.checkpoint):
        state = torch.load(a.checkpoint)
        if state["total"] != total or state["frames"] != n:
            sys.exit(f"train_depth: {a.checkpoint}: saved for {state['total']} steps on {state['frames']} frames, "
                     f"this run has {total} on {n}; remove it or pass the same settings")
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        sched.load_state_dict(state["sched"])
        rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        step = state["step"]
        print(f"train_depth: resumed {a.checkpoint} at step {step}/{total}", flush=True)
    model.train()
    while step < total:
        order = rng.permutation(n)
        for b in range(steps_per_epoch):
            if step >= total:
                break
            x, target = make_batch(train, order[b * a.batch:(b + 1) * a.batch], rng, True)
            loss = depth_loss(model(x), target)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            step += 1
            if step % 50 == 0 or step == total:
                print(f"train_depth: step {step}/{total} loss {loss.item():.4f} "
                      f"{time.time() - t1:.0f} s", flush=True)
        if a.checkpoint:
            state = {"model": model.state_dict(), "opt": opt.state_dict(), "sched": sched.state_dict(),
                     "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(), "step": step,
                     "total": total, "frames": n}
            torch.save(state, a.checkpoint + ".tmp")
            os.replace(a.checkpoint + ".tmp", a.checkpoint)
    t_train = time.time() - t1
    model.eval()

    report = {"train_seeds": a.train_seeds, "heldout_seeds": a.heldout_seeds, "train_frames": n,
              "epochs": a.epochs, "steps": total, "batch": a.batch, "data_s": round(t_data),
              "train_s": round(t_train), "input": [INPUT_W, INPUT_H],
              "parameters": sum(p.numel() for p in model.parameters())}
    if heldout:
        report["heldout"] = depth_metrics(model, heldout)
        print(f"train_depth: held-out {json.dumps(report['heldout'])}", flush=True)
    sample = heldout[0][0] if heldout else train[0][0]
    sample_in, _, _ = to_input(sample, np.zeros(sample.shape[:2], np.float32), 1.0, 1.0)
    meta = {"simslam.depth_schema": 1, "simslam.ref_focal_px": REF_FOCAL, "simslam.preprocess": PREPROCESS,
            "simslam.output": OUTPUT_KIND, "simslam.max_depth_m": MAX_DEPTH_M,
            "simslam.train_seeds": a.train_seeds, "simslam.steps": total}
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    export(model, a.out, a.fixtures, sample_in, meta)
    if a.report:
        with open(a.report, "w") as f:
            json.dump(report, f, indent=2)
    print(f"train_depth: done in {time.time() - t0:.0f} s (training {t_train:.0f} s)")


if __name__ == "__main__":
    main()
