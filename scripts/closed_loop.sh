#!/usr/bin/env bash
# The closed loop DNS -> frames -> reconstruct-images (issue 16; docs/closed-loop.md). For each run directory
# given (a run-dns output or a bundled reduced run: scene.toml and snapshots/ with the fluid or its plane
# averages), N snapshots spread evenly over its snapshots become N bursts of frames (render-frames --preset
# dns: the run's own experiment, the camera of run12, the beads moved by their DNS velocities within a
# burst); reconstruct-images turns them into a rheology profile, dns-profiles turns the same N snapshots into
# the DNS's own, and closed_loop.py compares them row by row against J (OUT/bias_vs_J.*; OUT/measured_fluid/
# the same with the DNS's u_f given to the image method as a measured fluid profile; OUT/drag_coupled/ with
# the drag-coupled fluid reconstruction); fit-rheology fits every side.
#
#   scripts/closed_loop.sh OUT_DIR [--bursts N] [--j-max J] LABEL=RUN_DIR [LABEL=RUN_DIR ...]
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=${RHEOBED_BIN:-$src/build/release}
out=${1:?usage: closed_loop.sh OUT_DIR [--bursts N] LABEL=RUN_DIR ...}
shift
bursts=8 jmax=0.01
runs=()
while (($#)); do
  case $1 in
    --bursts) bursts=$2; shift 2 ;;
    --j-max) jmax=$2; shift 2 ;;
    *=*) runs+=("$1"); shift ;;
    *) echo "closed_loop.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
((${#runs[@]})) || { echo "closed_loop.sh: give at least one LABEL=RUN_DIR" >&2; exit 2; }
mkdir -p "$out"
pairs=() pairs_mf=() pairs_dc=() image_dc_profiles=() dns_profiles=() dns_p_profiles=() image_profiles=() image_mf_profiles=()
for spec in "${runs[@]}"; do
  label=${spec%%=*} dir=${spec#*=}
  mapfile -t all < <(ls "$dir"/snapshots/snap_*.h5 | sort)
  n=${#all[@]}
  ((n > 0)) || { echo "closed_loop.sh: $dir has no snapshots" >&2; exit 2; }
  k=$((bursts < n ? bursts : n))
  pick=()
  for ((i = 0; i < k; i++)); do pick+=("${all[$((i * n / k))]}"); done
  # The DNS side on exactly these snapshots: a run directory of links to them.
  sel=$out/$label/selected
  rm -rf "$sel" && mkdir -p "$sel/snapshots"
  cp "$dir/scene.toml" "$sel/"
  for s in "${pick[@]}"; do ln -s "$(cd "$(dirname "$s")" && pwd)/$(basename "$s")" "$sel/snapshots/"; done
  "$bin/dns/analysis/dns-profiles" "$sel" --from 0 --to 1e9 --out "$out/$label/dns.h5" \
    --csv "$out/$label/dns.csv" >"$out/$label/dns-profiles.log"
  # ... and with the particles' rate in J (the image method's only rate; docs/closed-loop.md "The pore flow").
  "$bin/dns/analysis/dns-profiles" "$sel" --from 0 --to 1e9 --rate particles --out "$out/$label/dns_particle_rate.h5" \
    >>"$out/$label/dns-profiles.log"
  # ... and with the clear fluid above h_p: the measured fluid profile of the variant below.
  "$bin/dns/analysis/dns-profiles" "$sel" --from 0 --to 1e9 --keep-above-interface \
    --out "$out/$label/dns_with_fluid.h5" --csv "$out/$label/dns_with_fluid.csv" >>"$out/$label/dns-profiles.log"
  rm -rf "$out/$label/frames"
  "$bin/reconstruct/render-frames" --preset dns --snapshot "${pick[@]}" --bursts "$k" \
    --out "$out/$label/frames" >"$out/$label/render.log"
  "$bin/reconstruct/reconstruct-images" --frames "$out/$label/frames" --meta "$out/$label/frames/experiment.toml" \
    --out "$out/$label/image.h5" --csv "$out/$label/image.csv" --summary "$out/$label/image.json" \
    >"$out/$label/reconstruct.log" 2>&1
  # The variant with the fluid measured: the DNS's own <u_f>(y) above h_p (its profile's u_f_m_s, smoothed by
  # the coarse-graining kernel) instead of the Couette-Poiseuille reconstruction from Q_f, which separates
  # the reconstruction's bias (through the pore flux, i.e. phi) from the rest.
  # The measured profile is the DNS's rows at least a kernel half width above its h_p and below the top wall
  # (closure_y_max_m): nearer, the kernel reaches into the bed or is cut by the wall, and the parabola's
  # curvature fitted through those rows gave G 9.5 % under F on the reduced bed (675.4 against 675 N/m^3
  # without them).
  awk -F, '/^# scalar h_p_m=/ { split($0, a, "="); hp = a[2] }
    /^# scalar kernel_half_width_m=/ { split($0, a, "="); w = a[2] }
    /^# scalar closure_y_max_m=/ { split($0, a, "="); top = a[2] }
    /^#/ { print; next }
    !header { print; header = 1; next }
    $1 >= hp + w && $1 <= top { print }' "$out/$label/dns_with_fluid.csv" >"$out/$label/measured_fluid.csv"
  sed 's|^\[fluid\]$|[fluid]\nvelocity_profile = "../measured_fluid.csv"|' "$out/$label/frames/experiment.toml" \
    >"$out/$label/frames/experiment_measured_fluid.toml"
  "$bin/reconstruct/reconstruct-images" --frames "$out/$label/frames" \
    --meta "$out/$label/frames/experiment_measured_fluid.toml" --out "$out/$label/image_measured_fluid.h5" \
    --csv "$out/$label/image_measured_fluid.csv" --summary "$out/$label/image_measured_fluid.json" \
    >"$out/$label/reconstruct_measured_fluid.log" 2>&1
  # The variant with the drag-coupled fluid (processing.fluid_model; rheology/drag_coupled.hpp): the same
  # frames, the fluid reconstructed from Q_f by Brinkman's equation with a published drag instead of
  # u_f(h_p) = u_p,in.
  "$bin/reconstruct/reconstruct-images" --frames "$out/$label/frames" --meta "$out/$label/frames/experiment.toml" \
    --set 'processing.fluid_model="drag-coupled"' --out "$out/$label/image_drag_coupled.h5" \
    --csv "$out/$label/image_drag_coupled.csv" --summary "$out/$label/image_drag_coupled.json" \
    >"$out/$label/reconstruct_drag_coupled.log" 2>&1
  pairs_dc+=("$label=$out/$label/dns.h5,$out/$label/image_drag_coupled.h5")
  image_dc_profiles+=("$out/$label/image_drag_coupled.h5")
  pairs+=("$label=$out/$label/dns.h5,$out/$label/image.h5")
  pairs_mf+=("$label=$out/$label/dns.h5,$out/$label/image_measured_fluid.h5")
  dns_profiles+=("$out/$label/dns.h5") image_profiles+=("$out/$label/image.h5")
  dns_p_profiles+=("$out/$label/dns_particle_rate.h5")
  image_mf_profiles+=("$out/$label/image_measured_fluid.h5")
  # The frames are a few MB each run: kept only as their truth and experiment.
  find "$out/$label/frames" -name 'frame_*' -delete
done
/usr/bin/python3 "$src/scripts/closed_loop.py" "$out" "${pairs[@]}"
/usr/bin/python3 "$src/scripts/closed_loop.py" "$out/measured_fluid" "${pairs_mf[@]}"
/usr/bin/python3 "$src/scripts/closed_loop.py" "$out/drag_coupled" "${pairs_dc[@]}"
"$bin/fits/fit-rheology" "${dns_profiles[@]}" --j-max "$jmax" --out "$out/fit_dns.json" >/dev/null
"$bin/fits/fit-rheology" "${dns_p_profiles[@]}" --j-max "$jmax" --out "$out/fit_dns_particle_rate.json" >/dev/null
"$bin/fits/fit-rheology" "${image_profiles[@]}" --j-max "$jmax" --out "$out/fit_image.json" >/dev/null
"$bin/fits/fit-rheology" "${image_mf_profiles[@]}" --j-max "$jmax" --out "$out/fit_image_measured_fluid.json" \
  >/dev/null
"$bin/fits/fit-rheology" "${image_dc_profiles[@]}" --j-max "$jmax" --out "$out/fit_image_drag_coupled.json" \
  >/dev/null
/usr/bin/python3 "$src/scripts/compare_fits.py" "$out/fit_image_vs_dns.csv" \
  "DNS coarse grained (same snapshots)=$out/fit_dns.json" \
  "DNS coarse grained, the particles' rate in J=$out/fit_dns_particle_rate.json" \
  "image method on the rendered frames=$out/fit_image.json" \
  "image method, the DNS's u_f as the measured fluid=$out/fit_image_measured_fluid.json" \
  "image method, the drag-coupled fluid=$out/fit_image_drag_coupled.json"
