"""PyTorch twin of the candle benchmark `learner/benches/training_step.rs`.

The Rust project trains the networks of Qureshi et al. (intrinsically
motivated RL for human-robot interaction) with candle. This script runs *the
same* learning-phase step in PyTorch on the same machine, so the benchmark can
report the candle/PyTorch ratio. It mirrors the Rust side exactly:

* Networks (frames float32 in [0, 1], shape [B, 8, S, S]):
  - trunk: Conv(8->16, 9, stride 3, pad 1) -> ReLU -> MaxPool 2,
           Conv(16->32, 5) -> ReLU -> MaxPool 2,
           Conv(32->32, 5) -> ReLU -> MaxPool 2, flatten (NCHW order);
  - Qnet: two independent streams `gray` and `depth`, each
          trunk -> fc1 (256) -> ReLU -> out (4 q-values);
  - Pnet: trunk on gray frames -> fc1_image (256); one-hot action -> ac1 (256)
          -> ReLU; concat -> ReLU -> fc2 (128) -> ReLU -> fc3 (3 event logits);
  - a target Qnet (a frozen deep copy).
* One minibatch step (25 transitions):
  1. Pnet: BCE-with-logits loss, one plain SGD step (lr 0.00025);
  2. rewards from the *updated* Pnet: events predicted at 0.5, #correct ->
     neutral reward table [-0.1, 0, 0, 1];
  3. per Qnet stream: Bellman targets r + 0.9 * max_a' Q_target(s', a')
     (r alone at terminals), TD error clipped to [-1, 1], loss
     -(delta * q_a).sum(), and the DQN centred RMSprop step written by hand
     (g, g2 running means with decay 0.95, p -= lr * grad / sqrt(g2 - g^2 + 0.01)).
* Protocol: distinct random u8 states (numpy, seed 1) for minibatches*25 + 1
  steps, converted to float / 255 per minibatch at step time (as the Rust
  side converts u8 -> f32 per minibatch); 2 warm-up minibatches, then
  --minibatches timed ones; then the fused greedy action for one state at
  batch 1 (10 warm-up runs, --inference-runs timed), p50/p99 latency; peak RSS.

* --episode: a whole learning phase as the paper schedules it, the plain
  loop: --replays minibuffers (10) of --minibuffer (2000) transitions drawn
  without replacement from a memory of --memory transitions (by default the
  paper report's 13,938 steps per 10 minibuffers, scaled with --replays),
  each walked shuffled in minibatches of 25, every minibatch the step above
  (its target net evaluated on the minibatch's own next states). The states
  cycle through --distinct-states (1000) random ones, as in the Rust bench.
  One warm-up minibatch, then the timed phase, sampling included.

Run (from the repository root):

    /root/.cache/hri/torch-venv/bin/python learner/benches/pytorch_step.py --frame-size 198

Any virtual environment with torch works, e.g.

    python3 -m venv .venv && .venv/bin/pip install torch==2.13.0 numpy
    .venv/bin/python learner/benches/pytorch_step.py [--threads 2] [--channels-last]
"""

import argparse
import copy
import resource
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

# Hyper-parameters of the paper / the Rust TrainConfig defaults.
BATCH = 25
NUM_ACTIONS = 4
NUM_EVENTS = 3
FRAMES = 8
PNET_LR = 0.00025
GAMMA = 0.9
TD_CLIP = 1.0
RMS_LR = 0.00025
RMS_DECAY = 0.95
RMS_EPS = 0.01
# Neutral reward table indexed by the number of correctly predicted events.
REWARD_TABLE = torch.tensor([-0.1, 0.0, 0.0, 1.0])


def trunk_side(size: int) -> int:
    """Spatial side after the three conv/pool blocks (5 at S = 198)."""
    s = (size + 2 * 1 - 9) // 3 + 1  # c1: kernel 9, stride 3, padding 1
    s //= 2                          # pool
    s = s - 5 + 1                    # c2: kernel 5
    s //= 2
    s = s - 5 + 1                    # c3: kernel 5
    s //= 2
    return s


class Trunk(nn.Module):
    """The shared convolutional structure (each net has its own weights)."""

    def __init__(self):
        super().__init__()
        self.c1 = nn.Conv2d(FRAMES, 16, 9, stride=3, padding=1)
        self.c2 = nn.Conv2d(16, 32, 5, stride=1)
        self.c3 = nn.Conv2d(32, 32, 5, stride=1)

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        x = F.max_pool2d(F.relu(self.c1(x)), 2, 2)
        x = F.max_pool2d(F.relu(self.c2(x)), 2, 2)
        x = F.max_pool2d(F.relu(self.c3(x)), 2, 2)
        # Flatten in NCHW order (also under channels_last: flatten is logical).
        return x.flatten(1)


class QStream(Trunk):
    """One Qnet stream: trunk -> fc1 -> ReLU -> out (4 q-values)."""

    def __init__(self, flat: int):
        super().__init__()
        self.fc1 = nn.Linear(flat, 256)
        self.out = nn.Linear(256, NUM_ACTIONS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(F.relu(self.fc1(self.trunk(x))))


class Qnet(nn.Module):
    """Two independent streams, on gray and on depth frames."""

    def __init__(self, flat: int):
        super().__init__()
        self.gray = QStream(flat)
        self.depth = QStream(flat)


class Pnet(Trunk):
    """Event predictor: gray frames and the action -> 3 event logits."""

    def __init__(self, flat: int):
        super().__init__()
        self.fc1_image = nn.Linear(flat, 256)
        self.ac1 = nn.Linear(NUM_ACTIONS, 256)
        self.fc2 = nn.Linear(512, 128)
        self.fc3 = nn.Linear(128, NUM_EVENTS)

    def forward(self, gray: torch.Tensor, onehot: torch.Tensor) -> torch.Tensor:
        img = self.fc1_image(self.trunk(gray))
        act = F.relu(self.ac1(onehot))
        h = F.relu(torch.cat([img, act], 1))
        return self.fc3(F.relu(self.fc2(h)))


class CentredRmsprop:
    """DQN's centred RMSprop, by hand, with its own state per parameter."""

    def __init__(self, params):
        self.params = list(params)
        self.g = [torch.zeros_like(p) for p in self.params]
        self.g2 = [torch.zeros_like(p) for p in self.params]

    @torch.no_grad()
    def step(self):
        for p, g, g2 in zip(self.params, self.g, self.g2):
            grad = p.grad
            g.mul_(RMS_DECAY).add_(grad, alpha=1 - RMS_DECAY)
            g2.mul_(RMS_DECAY).addcmul_(grad, grad, value=1 - RMS_DECAY)
            denom = (g2 - g * g + RMS_EPS).sqrt_()
            p.addcdiv_(grad, denom, value=-RMS_LR)

    def zero_grad(self):
        for p in self.params:
            p.grad = None


def to_frames(u8, memory_format) -> torch.Tensor:
    """u8 [B, 8, S, S] (numpy or torch) -> f32 in [0, 1], as the Rust frames_tensor does."""
    x = u8 if isinstance(u8, torch.Tensor) else torch.from_numpy(u8)
    x = x.to(torch.float32).mul_(1.0 / 255.0)
    return x.contiguous(memory_format=memory_format)


# --bf16: the step's forward ops under CPU autocast (bf16 convs and matmuls,
# f32 weights and optimisers), to measure what oneDNN's bf16 kernels give.
BF16 = False


def train_step(nets, opts, mb, memory_format):
    """One learning-phase minibatch: Pnet SGD, Pnet rewards, both Qnet streams."""
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=BF16):
        train_step_f32(nets, opts, mb, memory_format)


def train_step_f32(nets, opts, mb, memory_format):
    pnet, qnet, target = nets
    pnet_opt, rms = opts
    # u8 -> f32 at step time, as on the Rust side.
    s = {m: to_frames(mb["s_" + m], memory_format) for m in ("gray", "depth")}
    s1 = {m: to_frames(mb["s1_" + m], memory_format) for m in ("gray", "depth")}
    action = torch.from_numpy(mb["action"])
    events = torch.from_numpy(mb["events"])
    terminal = torch.from_numpy(mb["terminal"])
    onehot = F.one_hot(action, NUM_ACTIONS).to(torch.float32)

    # 1. Pnet: one SGD step on BCE (mean over batch and events).
    pnet_opt.zero_grad(set_to_none=True)
    loss = F.binary_cross_entropy_with_logits(pnet(s["gray"], onehot), events)
    loss.backward()
    pnet_opt.step()

    # 2. Rewards from the updated Pnet: #correct events -> reward table.
    with torch.no_grad():
        predicted = (torch.sigmoid(pnet(s["gray"], onehot)) >= 0.5).to(torch.float32)
        correct = (predicted == events).sum(1)
        reward = REWARD_TABLE[correct]

    # 3. Each Qnet stream: Bellman targets from the target net, one RMSprop step.
    for m in ("gray", "depth"):
        stream = getattr(qnet, m)
        with torch.no_grad():
            next_max = getattr(target, m)(s1[m]).max(1).values
            targets = torch.where(terminal, reward, reward + GAMMA * next_max)
        q = stream(s[m])
        q_a = q.gather(1, action.unsqueeze(1)).squeeze(1)
        delta = (targets - q_a.detach()).clamp(-TD_CLIP, TD_CLIP)
        rms[m].zero_grad()
        (-(delta * q_a).sum()).backward()
        rms[m].step()


def fused_greedy(qnet, gray_u8, depth_u8, memory_format) -> int:
    """The actor's step: both streams at batch 1, normalised, averaged, argmax."""
    with torch.inference_mode():
        g = to_frames(gray_u8, memory_format)
        d = to_frames(depth_u8, memory_format)
        q_g = qnet.gray(g)[0]
        q_d = qnet.depth(d)[0]

        def normalise(q):
            s = q.abs().sum()
            return q / s if s.item() != 0.0 else torch.zeros_like(q)

        fused = 0.5 * (normalise(q_g) + normalise(q_d))
        return int(fused.argmax().item())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frame-size", type=int, default=198)
    ap.add_argument("--minibatches", type=int, default=40)
    ap.add_argument("--inference-runs", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--channels-last", action="store_true",
                    help="run nets and inputs in torch.channels_last memory format")
    ap.add_argument("--bf16", action="store_true",
                    help="the step under torch.autocast('cpu', bfloat16): a probe of oneDNN's bf16 kernels")
    ap.add_argument("--episode", action="store_true", help="time a whole learning phase (see above)")
    ap.add_argument("--replays", type=int, default=10)
    ap.add_argument("--minibuffer", type=int, default=2000)
    ap.add_argument("--memory", type=int, default=0, help="transitions in memory (0: the report's ratio)")
    ap.add_argument("--distinct-states", type=int, default=1000)
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    global BF16
    BF16 = args.bf16
    torch.manual_seed(1)
    size = args.frame_size
    side = trunk_side(size)
    assert side > 0, f"frame size {size} is too small for the trunk"
    flat = 32 * side * side
    memory_format = torch.channels_last if args.channels_last else torch.contiguous_format

    # Networks: Pnet, Qnet (two streams) and its frozen target copy.
    pnet = Pnet(flat)
    qnet = Qnet(flat)
    target = copy.deepcopy(qnet)
    for p in target.parameters():
        p.requires_grad_(False)
    for net in (pnet, qnet, target):
        net.to(memory_format=memory_format)
    pnet_opt = torch.optim.SGD(pnet.parameters(), lr=PNET_LR)
    rms = {m: CentredRmsprop(getattr(qnet, m).parameters()) for m in ("gray", "depth")}

    # Distinct random u8 steps: transition i is (state i, state i+1); only the
    # last transition is terminal.
    rng = np.random.default_rng(1)
    n_steps = BATCH * args.minibatches + 1
    gray = rng.integers(0, 256, size=(n_steps, FRAMES, size, size), dtype=np.uint8)
    depth = rng.integers(0, 256, size=(n_steps, FRAMES, size, size), dtype=np.uint8)
    actions = rng.integers(0, NUM_ACTIONS, size=n_steps - 1, dtype=np.int64)
    events = rng.integers(0, 2, size=(n_steps - 1, NUM_EVENTS)).astype(np.float32)
    terminal = np.zeros(n_steps - 1, dtype=bool)
    terminal[-1] = True

    def minibatch(k):
        i = slice(k * BATCH, (k + 1) * BATCH)
        j = slice(k * BATCH + 1, (k + 1) * BATCH + 1)
        return {
            "s_gray": gray[i], "s_depth": depth[i],
            "s1_gray": gray[j], "s1_depth": depth[j],
            "action": actions[i], "events": events[i], "terminal": terminal[i],
        }

    nets, opts = (pnet, qnet, target), (pnet_opt, rms)
    if args.episode:
        run_episode(args, nets, opts, memory_format, size)
        return

    # Warm-up: 2 minibatches (allocator, thread pool, page faults).
    for k in range(min(2, args.minibatches)):
        train_step(nets, opts, minibatch(k), memory_format)

    # Timed training.
    started = time.perf_counter()
    for k in range(args.minibatches):
        train_step(nets, opts, minibatch(k), memory_format)
    secs = time.perf_counter() - started
    transitions = BATCH * args.minibatches

    # Inference: fused greedy action for one fresh state at batch 1.
    g1 = rng.integers(0, 256, size=(1, FRAMES, size, size), dtype=np.uint8)
    d1 = rng.integers(0, 256, size=(1, FRAMES, size, size), dtype=np.uint8)
    lat = []
    for r in range(args.inference_runs + 10):
        t = time.perf_counter()
        fused_greedy(qnet, g1, d1, memory_format)
        if r >= 10:
            lat.append((time.perf_counter() - t) * 1000.0)
    lat.sort()

    def pct(p):  # index ((n - 1) * p) rounded half away from zero, as in the Rust bench
        return lat[int((len(lat) - 1) * p + 0.5)]

    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux
    layout = ", channels_last" if args.channels_last else ""
    print(f"backend            pytorch {torch.__version__} (threads {torch.get_num_threads()}{layout}{', bf16 autocast' if BF16 else ''})")
    print(f"frame size         {size}")
    print(f"minibatch          {BATCH}, {args.minibatches} minibatches")
    print(f"training           {transitions / secs:.1f} transitions/s ({transitions} transitions in {secs:.2f} s)")
    print(f"inference (fused)  p50 {pct(0.5):.2f} ms, p99 {pct(0.99):.2f} ms over {args.inference_runs} runs")
    print(f"peak RSS           {peak_mib:.0f} MiB")


def run_episode(args, nets, opts, memory_format, size):
    """The plain loop of one learning phase over a memory of shared frames."""
    replays, minibuffer = args.replays, args.minibuffer
    length = args.memory or round(replays * minibuffer * 13938 / 20000)
    k = min(args.distinct_states, length)
    rng = np.random.default_rng(1)
    # The frames stay u8 torch tensors, gathered per minibatch with
    # index_select: one copy of the u8 bytes, then one conversion to f32.
    gray = torch.from_numpy(rng.integers(0, 256, size=(k, FRAMES, size, size), dtype=np.uint8))
    depth = torch.from_numpy(rng.integers(0, 256, size=(k, FRAMES, size, size), dtype=np.uint8))
    actions = rng.integers(0, NUM_ACTIONS, size=997, dtype=np.int64)
    i = np.arange(length)
    events_all = np.stack([i % 7 == 0, i % 2 == 0, i % 3 == 0], 1).astype(np.float32)

    def minibatch(idx):
        now, nxt = torch.from_numpy(idx % k), torch.from_numpy((idx + 1) % k)
        return {
            "s_gray": gray.index_select(0, now), "s_depth": depth.index_select(0, now),
            "s1_gray": gray.index_select(0, nxt), "s1_depth": depth.index_select(0, nxt),
            "action": actions[idx % 997], "events": events_all[idx], "terminal": idx == length - 1,
        }

    train_step(nets, opts, minibatch(np.arange(BATCH)), memory_format)  # warm-up
    started = time.perf_counter()
    transitions = 0
    for _ in range(replays):
        buffer = np.sort(rng.choice(length, size=min(minibuffer, length), replace=False))
        rng.shuffle(buffer)
        for c in range(0, len(buffer), BATCH):
            idx = buffer[c:c + BATCH]
            train_step(nets, opts, minibatch(idx), memory_format)
            transitions += len(idx)
    secs = time.perf_counter() - started
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    layout = ", channels_last" if args.channels_last else ""
    print(f"backend            pytorch {torch.__version__} (threads {torch.get_num_threads()}{layout}), plain loop")
    print(f"frame size         {size}")
    print(f"episode            {replays} minibuffers of {minibuffer} from {length} transitions ({k} distinct states)")
    print(f"training           {transitions / secs:.1f} transitions/s ({transitions} transitions in {secs:.2f} s)")
    print(f"peak RSS           {peak_mib:.0f} MiB")


if __name__ == "__main__":
    main()
