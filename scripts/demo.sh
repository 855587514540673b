#!/usr/bin/env bash
# The README's main job: installs, builds, and runs the end-to-end demo on the bundled datasets, writing
# tables and the paper's figures to out/ (or the directory given as $1).
# Stages: (1) the Boyer 2011, Morris & Boulay 1999 and Einstein correlations, tabulated and plotted;
# (2) reconstruct-images on the two bundled frame sets (synthetic counterparts of the paper's runs 1 and
# 12, datasets/frames: beds that obey Boyer et al.'s rheology) with the paper's figure exp for each, then
# fit-rheology on the two profiles, beside the same fit of the beds' exact profiles;
# (3) fit-rheology on the synthetic profiles of datasets/rheology (certified parameters in truth.json);
# (4) run-dns on bundled scenes: a Poiseuille channel, and the reduced bed generated on 2 MPI ranks;
# (5) immersed boundaries: Zick & Homsy's array at phi = 0.125 and ten Cate's settling sphere E4, coarse;
# (6) the coupled engine: the reduced bed sheared by a viscous layer, 30 steps on 2 ranks, and
# dns-profiles on its snapshots: the depth profiles, both stress balances and their figures (a start-up
# transient of 0.03 s, not a steady state); (7) fit-rheology on the bundled DNS run's time blocks
# (datasets/dns/); (8) the paper's run chain on the narrowed bed: dns-profiles on the bundled runs and
# fit-rheology on DNS and image profiles together, with the paper's section 5 figures (out/figures/), and
# fit-rheology on the deeper bed's and the whole floor's Re8 continued to 140 t_base (datasets/dns/paper_deep,
# paper_full), and on those with PARTIES' sticking coefficient (paper_deep/match_re*_sticking, paper_narrow/
# match_re*_sticking);
# (9) the closed loop DNS -> frames -> reconstruct-images and the image method's bias against J.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
bin=build/release
mkdir -p "$out/correlations"
"$bin/rheology/rheology-correlations" --out "$out/correlations"
# Debian's matplotlib is installed for the system interpreter (not a pyenv one that may come first on PATH).
/usr/bin/python3 scripts/plot_correlations.py "$out/correlations"

# (2) the image method: frames -> h_p, phi(y), u_p(y) -> Couette-Poiseuille -> rheology profiles -> fits.
for run in run1 run12; do
  frames=datasets/frames/$run
  "$bin/reconstruct/reconstruct-images" --frames "$frames" --meta "$frames/experiment.toml" \
    --out "$out/experiments/$run.h5" --csv "$out/experiments/$run.csv" --summary "$out/experiments/$run.json" \
    --plots "$out/experiments/$run"
done
"$bin/fits/fit-rheology" "$out/experiments/run1.h5" "$out/experiments/run12.h5" \
  --out "$out/fits/experiments.json" --plots "$out/fits/experiments"
# The frames are rendered from beds that obey Boyer et al.'s rheology (datasets/frames/README.md): the same fit
# on the exact profiles of those beds is what the image method should find; the difference is its bias.
"$bin/fits/fit-rheology" datasets/frames/run1/exact_profile.csv datasets/frames/run12/exact_profile.csv \
  --out "$out/fits/experiments_exact.json" --plots "$out/fits/experiments_exact"
# The same frames with the drag-coupled fluid (processing.fluid_model; docs/reconstruct.md "The drag-coupled
# fluid"): the fluid streams through the top layer instead of moving with the top beads.
for run in run1 run12; do
  "$bin/reconstruct/reconstruct-images" --frames "datasets/frames/$run" --meta "datasets/frames/$run/experiment.toml" \
    --set 'processing.fluid_model="drag-coupled"' \
    --out "$out/experiments/${run}_drag_coupled.h5" --summary "$out/experiments/${run}_drag_coupled.json"
done
"$bin/fits/fit-rheology" "$out/experiments/run1_drag_coupled.h5" "$out/experiments/run12_drag_coupled.h5" \
  --out "$out/fits/experiments_drag_coupled.json"
/usr/bin/python3 scripts/compare_fits.py "$out/fits/image_vs_exact.csv" \
  "image method, bundled frames=$out/fits/experiments.json" \
  "image method, bundled frames, drag-coupled fluid=$out/fits/experiments_drag_coupled.json" \
  "exact profiles of the rendered beds=$out/fits/experiments_exact.json"

data=datasets/rheology
"$bin/fits/fit-rheology" "$data/boyer_bed_a.h5" "$data/boyer_bed_b.h5" --out "$out/fits/boyer_beds.json" \
  --plots "$out/fits/boyer_beds"
"$bin/fits/fit-rheology" "$data/sqrtj_manufactured.h5" --out "$out/fits/sqrtj_manufactured.json" \
  --plots "$out/fits/sqrtj_manufactured"

# (4) the DNS fluid core: a laminar Poiseuille channel relaxing to its discrete steady state; the DEM: the
# reduced bed settled on 2 ranks (z-slabs; out/dns/bed_reduced/bed.h5 and particles.xmf for ParaView).
"$bin/dns/run-dns" datasets/scenes/poiseuille.toml --out "$out/dns/poiseuille" 2>/dev/null
OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np 2 \
  "$bin/dns/run-dns" datasets/scenes/bed_reduced.toml --out "$out/dns/bed_reduced" 2>/dev/null
# (5) immersed boundaries (docs/ibm.md): the drag of a simple cubic array against Zick & Homsy's K = 4.292, and
# ten Cate's settling sphere E4 at d_p/lambda = 6 (coarse: ~15 s) against the PIV velocity.
"$bin/dns/ibm-array-drag" --phi 0.125 --cells-per-diameter 12 --retraction 0.3 | tee "$out/dns/array_drag.txt"
"$bin/dns/ibm-settling-sphere" --case E4 --cells-per-diameter 6 \
  --reference datasets/reference/tencate2002_velocity.csv --out "$out/dns/tencate_E4.csv" | tee "$out/dns/tencate_E4.txt"
# (6) the coupled engine: the reduced bed under its sheared viscous layer (immersed boundaries + DEM), 30 steps
# on 2 ranks (~20 s; out/dns/sheared_bed/particles.xmf and snapshots.xmf for ParaView).
OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np 2 \
  "$bin/dns/run-dns" datasets/scenes/sheared_bed_reduced.toml --set time.max_steps=30 --set output.progress_every=0 \
  --set output.snapshot_every=10 --out "$out/dns/sheared_bed" 2>/dev/null
"$bin/dns/analysis/dns-profiles" "$out/dns/sheared_bed" --from 0 --to 1 --out "$out/dns/sheared_bed_profile.h5" \
  --csv "$out/dns/sheared_bed_profile.csv" --summary "$out/dns/sheared_bed_profile.json" \
  --plots "$out/dns/sheared_bed_profile"
# (7) the bundled DNS run's profiles (datasets/dns/sheared_bed_reduced: the reduced sheared bed's steady window,
# four time blocks) through fit-rheology as replicates of one run, beside the image method's fit of (2).
"$bin/fits/fit-rheology" datasets/dns/sheared_bed_reduced/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_sheared_bed_reduced.json" --plots "$out/fits/dns_sheared_bed_reduced"
# The same window with the particles' rate du_p/dy in J instead of the fluid's (dns-profiles --rate particles,
# from the bundled reduced run): in this bed's slow layers the pore fluid's rate is the immersed boundary's
# leak (docs/closed-loop.md "The pore flow").
"$bin/dns/analysis/dns-profiles" datasets/dns/sheared_bed_reduced/reduced --from 0 --to 1e9 --rate particles \
  --blocks 4 --out "$out/dns/sheared_bed_reduced_particle_rate.h5" >/dev/null
"$bin/fits/fit-rheology" "$out"/dns/sheared_bed_reduced_particle_rate.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_sheared_bed_reduced_particle_rate.json"
# (8) the paper's run chain on the narrowed bed (datasets/dns/paper_narrow, docs/reference-runs.md): dns-profiles
# on the bundled reduced runs of Re17, Re33 and Re8 (their averaging windows; the fluid as plane averages), with
# the stress-balance figures; fit-rheology on the three DNS profiles and the two image profiles together, with
# the paper's section 5 figures; then the same fit of the DNS runs alone.
paper=datasets/dns/paper_narrow/match_re
dns_runs=()
for run in Re17 Re33 Re8; do
  "$bin/dns/analysis/dns-profiles" "$paper/$run/reduced" --from 0 --to 1e9 --out "$out/dns/paper/$run.h5" \
    --csv "$out/dns/paper/$run.csv" --summary "$out/dns/paper/$run.json" --plots "$out/dns/paper/${run}_balances"
  dns_runs+=("$out/dns/paper/$run.h5")
done
"$bin/fits/fit-rheology" "${dns_runs[@]}" "$out/experiments/run1.h5" "$out/experiments/run12.h5" \
  --out "$out/fits/expsim.json" --plots "$out/fits/expsim"
"$bin/fits/fit-rheology" "${dns_runs[@]}" --out "$out/fits/dns_paper.json" --plots "$out/fits/dns_paper"
# The deeper bed's Re8 continued to 140 t_base (datasets/dns/paper_deep; docs/reference-runs.md "A deeper
# bed"): its four time blocks as replicates.
"$bin/fits/fit-rheology" datasets/dns/paper_deep/match_re/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_deep_re8.json" --plots "$out/fits/dns_paper_deep_re8"
# The paper's whole floor at d_p/lambda = 6 (datasets/dns/paper_full; docs/reference-runs.md "The paper's
# whole floor"): Re8 continued to 140 t_base, its blocks likewise.
"$bin/fits/fit-rheology" datasets/dns/paper_full/match_re_6/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_full_re8.json" --plots "$out/fits/dns_paper_full_re8"
# The deeper bed with PARTIES' sticking coefficient mu_s = 0.8 (datasets/dns/paper_deep/match_re_sticking and
# match_re_6_sticking; docs/reference-runs.md "PARTIES' sticking coefficient"): Re8_140's blocks at d_p/lambda
# 8, with and without its locked base (static_bed rows), and at 6; the narrowed bed's at 6.
"$bin/fits/fit-rheology" datasets/dns/paper_deep/match_re_sticking/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_deep_sticking_re8.json"
"$bin/fits/fit-rheology" datasets/dns/paper_deep/match_re_sticking/Re8_140/profile.block_*.h5 --scheme replicates \
  --keep-static --out "$out/fits/dns_paper_deep_sticking_re8_keep_static.json"
"$bin/fits/fit-rheology" datasets/dns/paper_deep/match_re_6_sticking/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_deep_sticking_6_re8.json"
"$bin/fits/fit-rheology" datasets/dns/paper_narrow/match_re_6_sticking/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_narrow_sticking_6_re8.json"
# The narrowed bed with mu_s = 0.8 at d_p/lambda 8 (paper_narrow/match_re_sticking): Re8 over the paper's window
# and Re8_140, whose bases lock (static_bed rows left out by default).
"$bin/fits/fit-rheology" datasets/dns/paper_narrow/match_re_sticking/Re8/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_narrow_sticking_re8_window.json"
"$bin/fits/fit-rheology" datasets/dns/paper_narrow/match_re_sticking/Re8_140/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_narrow_sticking_re8.json"
# ... and at d_p/lambda 10 (paper_narrow/match_re_10_sticking: Re8 straight from Re67), its base locked higher.
"$bin/fits/fit-rheology" datasets/dns/paper_narrow/match_re_10_sticking/Re8/profile.block_*.h5 --scheme replicates \
  --out "$out/fits/dns_paper_narrow_sticking_10_re8_window.json"
/usr/bin/python3 scripts/compare_fits.py "$out/fits/dns_vs_image.csv" \
  "DNS Re17 Re33 Re8 (narrowed bed, d_p/lambda 8)=$out/fits/dns_paper.json" \
  "DNS Re8 to 140 t_base (deeper bed, d_p/lambda 8)=$out/fits/dns_paper_deep_re8.json" \
  "DNS Re8 to 140 t_base (the paper's whole floor, d_p/lambda 6)=$out/fits/dns_paper_full_re8.json" \
  "DNS Re8 to 140 t_base (deeper bed, mu_s 0.8, d_p/lambda 8)=$out/fits/dns_paper_deep_sticking_re8.json" \
  "DNS Re8 to 140 t_base (deeper bed, mu_s 0.8, d_p/lambda 8, static base kept)=$out/fits/dns_paper_deep_sticking_re8_keep_static.json" \
  "DNS Re8 to 140 t_base (deeper bed, mu_s 0.8, d_p/lambda 6)=$out/fits/dns_paper_deep_sticking_6_re8.json" \
  "DNS Re8 to 140 t_base (narrowed bed, mu_s 0.8, d_p/lambda 6)=$out/fits/dns_paper_narrow_sticking_6_re8.json" \
  "DNS Re8, the paper's window (narrowed bed, mu_s 0.8, d_p/lambda 8)=$out/fits/dns_paper_narrow_sticking_re8_window.json" \
  "DNS Re8 to 140 t_base (narrowed bed, mu_s 0.8, d_p/lambda 8)=$out/fits/dns_paper_narrow_sticking_re8.json" \
  "DNS Re8, the paper's window (narrowed bed, mu_s 0.8, d_p/lambda 10, from Re67)=$out/fits/dns_paper_narrow_sticking_10_re8_window.json" \
  "DNS reduced bed (static base), the fluid's rate=$out/fits/dns_sheared_bed_reduced.json" \
  "DNS reduced bed (static base), the particles' rate=$out/fits/dns_sheared_bed_reduced_particle_rate.json" \
  "image method, bundled frames=$out/fits/experiments.json" \
  "DNS and images together=$out/fits/expsim.json"
# (9) the closed loop (docs/closed-loop.md): frames rendered from the bundled DNS snapshots, reconstruct-images
# on them, against the DNS's own profile of the same snapshots: the image method's bias against J.
scripts/closed_loop.sh "$out/closed_loop" --bursts 8 Re17="$paper/Re17/reduced" Re33="$paper/Re33/reduced" \
  Re8="$paper/Re8/reduced"
# ... and on the reduced sheared bed, whose base is static (datasets/dns/sheared_bed_reduced/reduced): the
# image method where its A_c is measured where the method assumes it, down to J ~ 1e-5.
scripts/closed_loop.sh "$out/closed_loop_static_base" --bursts 8 reduced=datasets/dns/sheared_bed_reduced/reduced
# The paper's figures under the paper's names, with the data behind them (out/figures/figures.txt).
scripts/collect_figures.sh "$out"
echo "demo: results in $out/ (correlations/, experiments/, fits/, dns/); certified values in $data/truth.json," \
  "frame truths in datasets/frames/*/truth.json"
