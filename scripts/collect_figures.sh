#!/usr/bin/env bash
# The demo's figures under the paper's labels (fig:...), each with the data it is drawn from, in OUT/figures/:
#   muphivsJ_expsim      mu and phi against J, experiments (image method) and simulations (DNS) together
#   muphivsJ             mu/mu_c and phi/phi_c against J with the Boyer and Morris & Boulay curves
#   etavsphi             eta_s and eta_n against phi with the jamming insets
#   eta_s_hydro_contact  eta_s split into its hydrodynamic and contact parts (the DNS: only it has the split)
#   bed_momx_fluid_RUN, bed_momy_particle_RUN, bed_flow_RUN   the DNS stress balances and profiles of each run
#   closed_loop_bias_vs_J   the image method's bias on frames rendered from the DNS (the project's own)
#   closed_loop_static_base_bias_vs_J   the same on the reduced bed, whose base is static
# OUT/figures/figures.txt lists each figure's source and data.
#   scripts/collect_figures.sh OUT
set -euo pipefail
out=${1:?usage: collect_figures.sh OUT}
fig=$out/figures
rm -rf "$fig" && mkdir -p "$fig"
list=$fig/figures.txt
: >"$list"
take() {  # take NAME SOURCE_DIR SOURCE_STEM DATA...
  local name=$1 dir=$2 stem=$3
  shift 3
  [[ -f $dir/$stem.png ]] || { echo "collect_figures.sh: $dir/$stem.png is missing" >&2; exit 1; }
  cp "$dir/$stem.png" "$fig/$name.png"
  cp "$dir/$stem.pdf" "$fig/$name.pdf"
  mkdir -p "$fig/${name}_data"
  local files=()
  for d in "$@"; do cp "$dir/$d" "$fig/${name}_data/"; files+=("$d"); done
  echo "$name: $dir/$stem (data: ${files[*]})" >>"$list"
}
take muphivsJ_expsim "$out/fits/expsim" mu_phi_vs_J points.csv curves_vs_J.csv fit.json
take muphivsJ "$out/fits/expsim" scaled_vs_J points.csv curves_vs_J.csv fit.json boyer2011_mu_vs_J_fig2b_digitized.csv
take etavsphi "$out/fits/expsim" eta_vs_phi points.csv curves_vs_phi.csv fit.json
take eta_s_hydro_contact "$out/fits/dns_paper" eta_s_hydro_contact points.csv fit.json
for run in Re17 Re33 Re8; do
  take "bed_momx_fluid_$run" "$out/dns/paper/${run}_balances" fig_bed_momx depth_profiles.csv
  take "bed_momy_particle_$run" "$out/dns/paper/${run}_balances" fig_bed_momy depth_profiles.csv
  take "bed_flow_$run" "$out/dns/paper/${run}_balances" fig_bed_flow depth_profiles.csv
done
take closed_loop_bias_vs_J "$out/closed_loop" bias_vs_J rows.csv bias_vs_J.csv bias_vs_J.md
take closed_loop_static_base_bias_vs_J "$out/closed_loop_static_base" bias_vs_J rows.csv bias_vs_J.csv bias_vs_J.md
echo "collect_figures.sh: $(wc -l <"$list") figures in $fig"
