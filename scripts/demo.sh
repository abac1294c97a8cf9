#!/usr/bin/env bash
# Builds as needed, then runs the flagship case (the paper's Sec. III harmonic chain) into
# out/harmonic-chain/ and draws its Fig. 4 into out/fig4/; then the MD and SPAM column
# collapses (about half a minute) and their field-by-field comparison, out/collapse_fields.png.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/build.sh" >/dev/null
cd "$root"
build/bin/spam-run cases/harmonic-chain -o out/harmonic-chain "$@"
/usr/bin/python3 postproc/fig4_energy_error.py --spam-run build/bin/spam-run --case cases/harmonic-chain --out out/fig4
build/bin/spam-run cases/column-md -q -o out/column-md --force
build/bin/spam-run cases/column-spam-collapse -q -o out/column-spam-collapse --force
/usr/bin/python3 postproc/compare_fields.py out/column-md out/column-spam-collapse -o out/collapse_fields.png
echo "Open out/harmonic-chain/particles.pvd in ParaView; the figure is out/fig4/fig4_energy_error.png"
echo "MD against SPAM: out/collapse_fields.png (the RMS differences above); out/column-md/fields.pvd and"
echo "out/column-spam-collapse/fields.pvd open in ParaView side by side"
