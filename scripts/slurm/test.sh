#!/usr/bin/env bash
# The real Slurm test: submits a 3-shard offline evaluation of a small synthetic dataset
# (`lense slurm --submit`, with the feature-cache pre-pass) to the running cluster
# (scripts/slurm/start-local-cluster.sh), waits for the merge job, and compares the merged results.json with an unsharded run of the
# same command: identical apart from measured times (`seconds`) and the command line.
#
# Fails loudly when no cluster answers, a job fails or times out, or the results differ.
# LENSE_SLURM_FAIL_CHECK=1 makes the expected result wrong by one count of one confusion
# matrix: the test must then fail (CI requires it to), proving the comparison compares.
#
#   bash scripts/slurm/test.sh           # LENSE_BIN=path/to/lense to test another binary
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
timeout=${LENSE_SLURM_TIMEOUT:-600}
fail() {
    echo "slurm test: FAILED: $*" >&2
    exit 1
}

command -v jq >/dev/null || fail "jq is needed to compare the results"
command -v sbatch >/dev/null || fail "no sbatch: start the cluster with scripts/slurm/start-local-cluster.sh"
node=$(sinfo --noheader --nodes=localhost --format=%t 2>&1) ||
    fail "sinfo does not answer ($node): start scripts/slurm/start-local-cluster.sh"
[[ $node =~ ^(idle|mix|alloc)$ ]] || fail "the node localhost is '$node', not idle"

if [[ -z ${LENSE_BIN:-} ]]; then
    (cd "$root" && cargo build -q -p lense) || fail "cargo build -p lense failed"
    LENSE_BIN=${CARGO_TARGET_DIR:-$root/target}/debug/lense
fi
[[ -x $LENSE_BIN ]] || fail "$LENSE_BIN is not an executable"

work=$(mktemp -d "${TMPDIR:-/tmp}/lense-slurm-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
"$LENSE_BIN" synth --out data --categories 4 --instances 2 --views 6 >/dev/null
eval_args=(eval offline data --method good,esf,ensemble:good+esf --folds 3 --distance-sweep
    --category-subsets 2,3 --noise 2mm --seed 7)

"$LENSE_BIN" "${eval_args[@]}" --out whole >whole.log 2>&1 || fail "the unsharded run failed: $(tail -n 5 whole.log)"
"$LENSE_BIN" slurm --shards 3 --out job --feature-cache cache --submit -- "${eval_args[@]}" | tee submit.log
merge_job=$(sed -n 's/.*merge job \([0-9][0-9]*\).*/\1/p' submit.log)
[[ -n $merge_job ]] || fail "no merge job id in lense slurm's answer"

state=
for ((waited = 0; waited < timeout; waited += 2)); do
    line=$(scontrol show job "$merge_job" --oneliner 2>/dev/null || true)
    state=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$line")
    reason=$(sed -n 's/.*Reason=\([A-Za-z_]*\).*/\1/p' <<<"$line")
    case $state in
    COMPLETED) break ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
        cat job/logs/*.out >&2 || true
        fail "merge job $merge_job ended $state"
        ;;
    esac
    if [[ $reason == DependencyNeverSatisfied ]]; then
        cat job/logs/*.out >&2 || true
        scancel "$merge_job" || true
        fail "a shard failed, so merge job $merge_job can never run"
    fi
    sleep 2
done
[[ $state == COMPLETED ]] || {
    scancel "$merge_job" 2>/dev/null || true
    fail "merge job $merge_job not done after ${timeout}s (state '${state:-unknown}')"
}
echo "slurm test: merge job $merge_job completed after ~${waited}s"
# 48 views × 2 representations, described once by the pre-pass (the noisy views by the shards).
cached=$(find cache -name '*.f32' | wc -l)
((cached >= 96)) || fail "the feature cache holds $cached entries, expected at least 96"
grep -q "feature vectors computed" job/logs/cache-0.out || fail "the cache pre-pass did not run"
cat job/logs/merge.out

normalise='walk(if type == "object" then del(.seconds, .command) else . end)'
jq -S "$normalise" whole/results.json >expected.json
if [[ ${LENSE_SLURM_FAIL_CHECK:-0} == 1 ]]; then
    echo "slurm test: fail check: expecting one count more in the first confusion matrix"
    jq '.methods[(.methods | keys_unsorted[0])].confusion[0][0] += 1' expected.json >tampered.json
    mv tampered.json expected.json
fi
jq -S "$normalise" job/merged/results.json >merged.json
diff -u expected.json merged.json || fail "the merged results differ from the unsharded run's"
for csv in whole/*.csv; do
    name=$(basename "$csv")
    [[ -f job/merged/$name ]] || fail "the merge did not write $name"
done
echo "slurm test: passed — 3 shards on Slurm merged to the unsharded results (times apart)"
