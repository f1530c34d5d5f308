#!/usr/bin/env bash
# Fast-path rollout throughput (DESIGN 5), real work end to end except the trainer: a
# rollout_worker with a fixed weight file (dual, unlimited quota) steps 16 environments,
# builds and signs every chunk and publishes it on LCM (host-local, nobody need listen).
#   rollout.worker.steps_per_s  one worker pinned to core 0
#   rollout.all.steps_per_s     two workers at once, one per core (sum)
# usage: bench_rollout.sh DEVEL_DIR BUILD_DIR [seconds]
set -euo pipefail
DEVEL="$1"
BUILD="$2"
SECONDS_PER_RUN="${3:-10}"
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
BIN="${DEVEL}/lib/rollout_worker/rollout_worker"
WEIGHTS="${BUILD}/rollout_worker/test_data/dual_v0.uavw"
PY="${PYTHON:-${ROOT}/.venv/bin/python}"
for f in "${BIN}" "${WEIGHTS}"; do
  [ -e "${f}" ] || { echo "bench_rollout: ${f} missing: run make build" >&2; exit 1; }
done
TMP="$(mktemp -d)"
trap 'rm -rf "${TMP}"' EXIT
run_worker() {  # core producer_id output
  taskset -c "$1" "${BIN}" --config "${ROOT}/src/rollout_worker/config/rollout_worker.yaml" \
    --key_file "${ROOT}/config/lcm_hmac.key" --channel_prefix "BENCHRW$$_" --weights "${WEIGHTS}" \
    --producer_id "$2" --num_envs 16 --duration_s "${SECONDS_PER_RUN}" --status_period_s 0 --print_stats \
    > "$3" 2>/dev/null
}

run_worker 0 1 "${TMP}/one.txt"
run_worker 0 1 "${TMP}/all_1.txt" & a=$!
run_worker 1 2 "${TMP}/all_2.txt" & b=$!
wait "${a}" "${b}"

"${PY}" - "${TMP}" <<'PY'
import json, sys
def stats(path):
    for line in open(path):
        if line.startswith("STATS "):
            return json.loads(line[6:])
    raise SystemExit(f"bench_rollout: no STATS line in {path}")
d = sys.argv[1]
one = stats(f"{d}/one.txt")
both = [stats(f"{d}/all_{i}.txt") for i in (1, 2)]
total = sum(s["steps_per_s"] for s in both)
print(f"rollout worker, dual, 16 envs, 1 core: {one['steps_per_s']:.0f} steps/s "
      f"({1e6 / one['steps_per_s'] * 16:.0f} us per tick of 16 envs, {one['episodes']} episodes, "
      f"{one['chunks']} chunks, {one['publish_failures']} publish failures)")
print(f"two workers at once (one per core): {both[0]['steps_per_s']:.0f} + {both[1]['steps_per_s']:.0f} "
      f"= {total:.0f} steps/s")
for name, value in (("rollout.worker.steps_per_s", one["steps_per_s"]), ("rollout.all.steps_per_s", total)):
    print("BENCH " + json.dumps({"name": name, "value": round(value, 1), "unit": "steps/s"}))
PY
