"""Two ways the PPO update's LSTMs could run faster on CPU, and its arithmetic floor (#24).

    python benchmarks/update_lstm_paths.py --out benchmarks/results/issue24/update_lstm_paths.md

1. oneDNN's fused RNN kernel (what ``nn.LSTM`` uses on CPU when ``torch.backends.mkldnn`` is
   enabled, the default) against PyTorch's own per-step kernels: one whole default update
   (LSTM-PPO defaults, 10 epochs x 8 minibatches on one 2,048-frame batch), from the same weights.
2. The actor's and the critic's LSTMs (hidden 64 each, both read the same normalised
   observation) as one LSTM of hidden 128 — block-diagonal weights would make it the same
   function — against two calls: forward and backward of one minibatch's sequences
   (16 sequences x 16 steps). One call would pay per-call overhead once; it only helps if the
   two small calls are overhead-bound.
3. The same update on the batch with no episode start inside a training sequence (timing only):
   what cutting sequences at episode starts costs (each piece is a row of its own in the LSTM).
4. The update's arithmetic alone (the same modules and minibatches, forward + backward + Adam,
   a sum for the loss): the bound on any faster implementation of the same defaults.

Timings alternate the variants and keep the best of ``--repeats`` rounds, so a variant is not
favoured by the machine's load at the time; read the ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from machine_info import gym_step_rate, machine
from profile_update import collected_batch  # beside this script
from torch import nn

from epistrap.api import compose_config, md_table


def best_of(fns: dict, repeats: int) -> dict[str, float]:
    """Seconds per call of each function: the best of ``repeats`` alternating rounds."""
    times = {k: float("inf") for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k] = min(times[k], time.perf_counter() - t0)
    return times


def arithmetic_only(tr, batch):
    """The update's arithmetic alone: the agent's own memories and heads, forward + backward +
    Adam over the same 10 x 8 minibatches (16 sequences x 16 steps, one piece each), with a sum
    for the loss and the minibatches cut beforehand: no PPO loss, GAE, clipping or data
    handling. What any implementation of these defaults pays per update."""
    a = tr.agent
    items = tr.items(batch)
    x = a.obs_norm(items["observation"]).detach()
    keys = [k for m in (a.actor_memory, a.critic_memory) for k in m.in_keys[1:3]]
    h0 = [items[k][:, 0].transpose(0, 1).contiguous() for k in keys]
    cuts = torch.arange(x.shape[0]).chunk(int(tr.a.num_minibatches))
    params = [p for m in (a.actor_memory, a.critic_memory, a.loc_net, a.value_net)
              for p in m.parameters()]  # fmt: skip
    opt = torch.optim.Adam(params, lr=1e-6, fused=True)

    def fn():
        torch.backends.mkldnn.enabled = True  # the default kernels (another row turns them off)
        for _ in range(int(tr.a.epochs)):
            for idx in cuts:
                ya, _ = a.actor_memory.lstm(x[idx], (h0[0][:, idx], h0[1][:, idx]))
                yc, _ = a.critic_memory.lstm(x[idx], (h0[2][:, idx], h0[3][:, idx]))
                loc, scale = a.loc_net(ya)
                loss = loc.sum() + scale.sum() + a.value_net(yc).sum()
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()

    return fn


def update_rows(repeats: int, gym_rate: float) -> list[list[str]]:
    from epistrap.api import PPOTrainer

    cfg = compose_config("train", ["progress=false", "agent.checkpoint_interval=0"])
    tr = PPOTrainer(cfg, Path(tempfile.mkdtemp()))
    batch = collected_batch(tr)
    start = tr.state_dict()

    one_piece = batch.clone()  # timing only: no episode start inside a training sequence
    one_piece["is_init"][:] = False
    one_piece["is_init"][:, :: int(tr.a.seq_len)] = True

    def run(mkldnn: bool, data=batch):
        def fn():
            torch.backends.mkldnn.enabled = mkldnn
            tr.load_state_dict(start)
            tr.update(data.clone())

        return fn

    try:
        t = best_of({"oneDNN": run(True), "native": run(False), "one_piece": run(True, one_piece),
                     "floor": arithmetic_only(tr, batch)}, repeats)  # fmt: skip
    finally:
        torch.backends.mkldnn.enabled = True
    fpb = tr.frames_per_batch

    def cap(sec: float) -> str:  # the async loop's bound if the update took this long
        return f"; caps async training at {fpb / sec / gym_rate:.2f}× gym"

    return [
        ["one update, oneDNN's RNN kernel (default)", f"{t['oneDNN']:.3f} s{cap(t['oneDNN'])}",
         "1.00×"],
        ["one update, PyTorch's per-step kernels", f"{t['native']:.3f} s",
         f"{t['native'] / t['oneDNN']:.2f}×"],
        ["the same update with no episode start inside a training sequence (timing only: each "
         "sequence one piece, as in long episodes)", f"{t['one_piece']:.3f} s{cap(t['one_piece'])}",
         f"{t['one_piece'] / t['oneDNN']:.2f}×"],
        ["its arithmetic alone (same modules and minibatches, forward + backward + Adam, no "
         "PPO loss or data handling)", f"{t['floor']:.3f} s{cap(t['floor'])}",
         f"{t['floor'] / t['oneDNN']:.2f}×"],
    ]  # fmt: skip


def lstm_rows(repeats: int, calls: int = 20) -> list[list[str]]:
    seqs, steps, obs_dim, hidden = 16, 16, 17, 64
    actor, critic = (
        nn.LSTM(obs_dim, hidden, batch_first=True),
        nn.LSTM(obs_dim, hidden, batch_first=True),
    )
    both = nn.LSTM(obs_dim, 2 * hidden, batch_first=True)
    x = torch.randn(seqs, steps, obs_dim)
    h = [torch.randn(1, seqs, hidden) for _ in range(4)]

    def two():
        for _ in range(calls):
            ya, _ = actor(x, (h[0], h[1]))
            yc, _ = critic(x, (h[2], h[3]))
            (ya.sum() + yc.sum()).backward()

    def one():
        for _ in range(calls):
            y, _ = both(x, (torch.cat([h[0], h[2]], -1), torch.cat([h[1], h[3]], -1)))
            y.sum().backward()

    t = best_of({"two": two, "one": one}, repeats)
    us = {k: v / calls * 1e6 for k, v in t.items()}
    return [
        ["actor and critic LSTMs (hidden 64), two calls, forward + backward", f"{us['two']:.0f} µs",
         "1.00×"],
        ["one LSTM of hidden 128 for both, forward + backward", f"{us['one']:.0f} µs",
         f"{us['one'] / us['two']:.2f}×"],
    ]  # fmt: skip


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="benchmarks/results/issue24/update_lstm_paths.md")
    ap.add_argument("--repeats", type=int, default=5, help="alternating rounds per variant")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)  # the update's core in async training
    gym_rate = gym_step_rate(5.0)
    rows = update_rows(args.repeats, gym_rate) + lstm_rows(6 * args.repeats)
    m = machine()
    text = "\n".join(
        [
            f"Measured by `python benchmarks/update_lstm_paths.py --out {args.out}` at commit "
            f"{m['commit']} on {m['cores']} cores ({m['cpu']}), torch threads 1, best of "
            f"{args.repeats} alternating rounds (the LSTM rows {6 * args.repeats}); gymnasium "
            f"Walker2d {gym_rate:,.0f} steps/s in the same run (`throughput.py`'s reference).",
            "",
            md_table(["what", "time", "× the first row of its pair"], rows),
            "",
        ]
    )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
