#!/usr/bin/env bash
# Runs, in one sitting, aerotrack's benchmarks and their Python peers, then writes the
# ratio table of docs/PERFORMANCE.md to target/perf/table.md. Everything it runs is in
# this repository: the criterion benches and the scripts beside this file.
#   python3 -m venv target/venv && target/venv/bin/pip install torch numpy gymnasium ./python
#   (./python: the aerotrack wheel, for bench_step.py; without it that script is skipped)
#   bash bench/run_all.sh            (PYTHON=... picks another interpreter)
#   AEROTRACK_SIMD=avx2 ATEN_CPU_CAPABILITY=avx2 MKL_ENABLE_INSTRUCTIONS=AVX2 \
#     ONEDNN_MAX_CPU_ISA=AVX2 PERF_OUT=target/perf-avx2 bash bench/run_all.sh
#                                    (both sides at AVX2 on an AVX-512 machine, kept apart)
#   ATEN_CPU_CAPABILITY pins ATen's own kernels only. MKL (torch.mm, the GRU's products) picks
#   its code path itself: MKL_ENABLE_INSTRUCTIONS=AVX2 asks it for AVX2, and on an AMD CPU it
#   ran the same path under every setting tried (docs/PERFORMANCE.md), so record what you set.
# Keep the machine otherwise idle: the Python side waits for that itself, criterion does not.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${PERF_OUT:-target/perf}
mkdir -p "$out"
py=${PYTHON:-}
if [ -z "$py" ]; then
  if [ -x target/venv/bin/python ]; then py=target/venv/bin/python; else py=python3; fi
fi
{
  date -u +"%Y-%m-%dT%H:%M:%SZ"
  lscpu | grep -E "Model name|^CPU\(s\)|L2 cache"
  echo "SIMD: $(grep -o -w -E 'avx2|fma|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' ')"
  rustc --version
  echo "AEROTRACK_SIMD=${AEROTRACK_SIMD:-native} ATEN_CPU_CAPABILITY=${ATEN_CPU_CAPABILITY:-native} MKL_ENABLE_INSTRUCTIONS=${MKL_ENABLE_INSTRUCTIONS:-unset} ONEDNN_MAX_CPU_ISA=${ONEDNN_MAX_CPU_ISA:-unset}"
  "$py" -c "import sys, torch, numpy; print('python', sys.version.split()[0], 'torch', torch.__version__, 'numpy', numpy.__version__)"
  "$py" -c "import gymnasium; print('gymnasium', gymnasium.__version__)" || echo "gymnasium: not installed"
} > "$out/machine.txt"
cargo bench -p aerotrack-ppo --bench ppo 2>&1 | tee "$out/bench_ppo.txt" | grep -E "^ppo/|time:" || true
cargo bench -p aerotrack-ppo --bench peers 2>&1 | tee "$out/bench_peers.txt" | grep -E "^peers/|time:" || true
cargo bench -p aerotrack-recognition --bench srm 2>&1 | tee "$out/bench_srm.txt" | grep -E "time:|^srm" || true
cargo bench -p aerotrack-sim --bench sim 2>&1 | tee "$out/bench_sim.txt" | grep -E "^env/|^vec_env/|time:" || true
"$py" bench/peer_torch.py --threads 1 --json "$out/torch_1.json" | tee "$out/torch_1.txt"
"$py" bench/torch_aerotrack.py --threads 1 --json "$out/torch_ours_1.json" | tee "$out/torch_ours_1.txt"
"$py" bench/torch_aerotrack.py --threads 2 --json "$out/torch_ours_2.json" | tee "$out/torch_ours_2.txt"
if "$py" -c "import aerotrack" 2>/dev/null; then
  "$py" bench/bench_step.py --seconds 1 --rounds 3 --json "$out/env_step.json" | tee "$out/env_step.txt"
else
  echo "bench/bench_step.py skipped: aerotrack is not installed for $py (pip install ./python)" \
    | tee "$out/env_step.txt"
fi
"$py" bench/table.py "$out" > "$out/table.md"
cat "$out/table.md"
