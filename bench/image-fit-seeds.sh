#!/usr/bin/env bash
# The image method's μ_c and φ_c over renderings (issue 15: "on rheology-consistent frames μ_c within 0.02
# and φ_c within 0.01 of the √J fit of the exact profile"): N seeds of the two bundled runs' presets (run 1;
# run 12 at the bundled 480 px width; 4 bursts each, as datasets/frames/README.md), reconstruct-images with
# the paper's Couette–Poiseuille fluid and with the drag-coupled fluid, fit-rheology on each pair of runs;
# the table's rows are the seeds, then the mean and standard deviation, then the exact profiles' fit (the
# beds' bed flow does not depend on the seed). Separates the method's bias (the mean against the exact fit)
# from the spread of one rendering (the standard deviation): the bundled frames are seed 1 and 12.
# BURSTS (default 4, the bundled frames') is the frames-averaged knob: each burst is a new packing of the
# bed, so the per-bin phi noise that phi_c's extrapolation amplifies falls with it; seconds= is the
# wall time of the whole study (render, two reconstructions and the fits, all seeds).
# SET... (after BURSTS): experiment keys for both reconstructions, as reconstruct-images --set takes them
# (e.g. processing.piv_segment=true).
# usage: bench/image-fit-seeds.sh BUILD_DIR [N=8] [WORK=/tmp/image-fit-seeds] [BURSTS=4] [SET...]
# Last line: image_fit_seeds seeds=N mu_c_cp=M±S phi_c_cp=... mu_c_dc=... phi_c_dc=... mu_c_exact=... phi_c_exact=...
#            bursts=B seconds=T
set -euo pipefail
build=$1 n=${2:-8} work=${3:-/tmp/image-fit-seeds} bursts=${4:-4}
sets=()
for kv in "${@:5}"; do sets+=(--set "$kv"); done
start=$(date +%s.%N)
src=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$work" && mkdir -p "$work"
"$build/fits/fit-rheology" "$src/datasets/frames/run1/exact_profile.csv" "$src/datasets/frames/run12/exact_profile.csv" \
  --out "$work/fit_exact.json" >/dev/null
for ((s = 1; s <= n; s++)); do
  for run in run1 run12; do
    d=$work/$s/$run
    width=() && [ "$run" = run12 ] && width=(--width 480)
    "$build/reconstruct/render-frames" --preset "$run" "${width[@]}" --bursts "$bursts" --seed "$((1000 * s + ${#run}))" \
      --out "$d/frames" >/dev/null
    # A failed reconstruction stops the study with its message (it stopped silently before: set -e).
    "$build/reconstruct/reconstruct-images" --frames "$d/frames" --meta "$d/frames/experiment.toml" \
      ${sets[@]+"${sets[@]}"} --out "$d/cp.h5" >/dev/null 2>"$d/cp.log" || { echo "image-fit-seeds: $d: $(tail -1 "$d/cp.log")" >&2; exit 1; }
    "$build/reconstruct/reconstruct-images" --frames "$d/frames" --meta "$d/frames/experiment.toml" \
      ${sets[@]+"${sets[@]}"} --set 'processing.fluid_model="drag-coupled"' --out "$d/dc.h5" >/dev/null 2>"$d/dc.log" ||
      { echo "image-fit-seeds: $d: $(tail -1 "$d/dc.log")" >&2; exit 1; }
    rm -rf "$d/frames"
  done
  for m in cp dc; do
    "$build/fits/fit-rheology" "$work/$s/run1/$m.h5" "$work/$s/run12/$m.h5" --out "$work/$s/fit_$m.json" \
      >/dev/null 2>&1 || echo '{}' >"$work/$s/fit_$m.json"
  done
done
/usr/bin/python3 - "$work" "$n" "$bursts" "$start" <<'PY'
import json, statistics, sys, time
work, n, bursts = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
seconds = time.time() - float(sys.argv[4])
def get(path, key):
    j = json.load(open(path))
    v = j.get(key, {})
    v = v.get("value") if isinstance(v, dict) else v
    return float("nan") if v is None else float(v)
rows = []
print("| seed | μ_c, Couette–Poiseuille | φ_c, Couette–Poiseuille | μ_c, drag-coupled | φ_c, drag-coupled |")
print("|---|---|---|---|---|")
for s in range(1, n + 1):
    r = [get(f"{work}/{s}/fit_{m}.json", k) for m in ("cp", "dc") for k in ("mu_c", "phi_c")]
    rows.append(r)
    print("| %d | %.3f | %.3f | %.3f | %.3f |" % (s, *r))
cols = list(zip(*rows))
ok = [[v for v in c if v == v] for c in cols]
mean = [statistics.mean(c) for c in ok]
sd = [statistics.stdev(c) if len(c) > 1 else float("nan") for c in ok]
print("| mean ± sd | " + " | ".join("%.3f ± %.3f" % (m, d) for m, d in zip(mean, sd)) + " |")
ex = [get(f"{work}/fit_exact.json", k) for k in ("mu_c", "phi_c")]
print("| exact profiles | %.3f | %.3f | %.3f | %.3f |" % (ex[0], ex[1], ex[0], ex[1]))
print("image_fit_seeds seeds=%d mu_c_cp=%.3f±%.3f phi_c_cp=%.3f±%.3f mu_c_dc=%.3f±%.3f phi_c_dc=%.3f±%.3f "
      "mu_c_exact=%.3f phi_c_exact=%.3f bursts=%d seconds=%.0f" % (n, mean[0], sd[0], mean[1], sd[1], mean[2], sd[2],
                                                                mean[3], sd[3], *ex, bursts, seconds))
PY
