#!/usr/bin/env bash
# Runs, in one sitting, aerotrack's network benchmarks and their PyTorch peers, then writes
# the ratio table of docs/PERFORMANCE.md to target/perf/table.md.
#   bash bench/run_all.sh          (needs: python3 -m pip install torch numpy)
# Keep the machine otherwise idle: the Python side waits for that itself, criterion does not.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/perf
mkdir -p "$out"
shared=../shared/bench
{
  date -u +"%Y-%m-%dT%H:%M:%SZ"
  lscpu | grep -E "Model name|^CPU\(s\)|L2 cache|Flags" | cut -c1-160 | sed 's/Flags:.*\(avx512f\).*/Flags: ... avx512f .../'
  rustc --version
  python3 -c "import torch; print('torch', torch.__version__)"
} > "$out/machine.txt"
cargo bench -p aerotrack-ppo --bench ppo 2>&1 | tee "$out/bench_ppo.txt" | grep -E "^ppo/|time:" || true
cargo bench -p aerotrack-ppo --bench peers 2>&1 | tee "$out/bench_peers.txt" | grep -E "^peers/|time:" || true
cargo bench -p aerotrack-recognition --bench srm 2>&1 | tee "$out/bench_srm.txt" | grep -E "time:|^srm" || true
python3 "$shared/bench_torch.py" --threads 1 --json "$out/torch_1.json" | tee "$out/torch_1.txt"
python3 bench/torch_aerotrack.py --threads 1 --json "$out/torch_ours_1.json" | tee "$out/torch_ours_1.txt"
python3 bench/torch_aerotrack.py --threads 2 --json "$out/torch_ours_2.json" | tee "$out/torch_ours_2.txt"
python3 bench/table.py "$out" > "$out/table.md"
cat "$out/table.md"
