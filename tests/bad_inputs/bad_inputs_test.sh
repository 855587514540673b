#!/usr/bin/env bash
# The bad-input matrix: every program on every class of bad input (base/program.hpp, README "Program
# conventions"). Each row asserts
#   (1) exit code 2,
#   (2) stderr is exactly one line, starting with "PROGRAM: " and containing the given substrings (the file
#       and the field, key or option at fault),
#   (3) no partial output: the row's scratch directory (inputs and requested outputs) and any other watched
#       path are unchanged afterwards (checksums of names, types and contents; absent paths stay absent).
# A failing row prints its command, exit code and full stderr. The table of rows (program, class, what was
# given, exit code, message) is written to $BAD_INPUTS_DOC when set (docs/bad-inputs.md); BAD_INPUTS_KEEP=1
# keeps the scratch directory:
#   BAD_INPUTS_DOC=docs/bad-inputs.md bash tests/bad_inputs/bad_inputs_test.sh build/release . mpirun
# usage: bad_inputs_test.sh BUILD_DIR SOURCE_DIR [MPIRUN]
set -u
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) mpirun=${3:-mpirun}
source "$src/tests/cli_lib.sh"
# BAD_INPUTS_KEEP=1: keep the scratch directory (each row's inputs in $TMP/rNN) to rerun a failing row.
if [ -n "${BAD_INPUTS_KEEP:-}" ]; then trap - EXIT; echo "scratch directory kept: $tmp"; fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
fit=$build/fits/fit-rheology mkd=$build/fits/make-rheology-datasets cor=$build/rheology/rheology-correlations
rec=$build/reconstruct/reconstruct-images ren=$build/reconstruct/render-frames dns=$build/dns/run-dns
prof=$build/dns/analysis/dns-profiles
py=/usr/bin/python3
# -q: without mpirun's own notices ("Primary job terminated normally, but 1 process returned ..."), so that
# stderr is the program's.
np3=("$mpirun" --allow-run-as-root --oversubscribe -q -np 3)
np2=("$mpirun" --allow-run-as-root --oversubscribe -q -np 2)
started=$SECONDS

# ---------------------------------------------------------------------------------------------------------
# The row machinery.
n=0
rows_md=$tmp/rows.md failures=$tmp/failures.txt
: >"$rows_md"
: >"$failures"
# new_row: the next row's scratch directory $R (inputs prepared there, outputs requested there).
new_row() {
  n=$((n + 1))
  R=$tmp/r$n
  mkdir -p "$R"
}
# tree_sum PATH: "absent", or a checksum of a file, or of a directory's names, types and contents.
tree_sum() {
  if [ ! -e "$1" ] && [ ! -L "$1" ]; then
    echo absent
  elif [ -d "$1" ]; then
    (cd "$1" && find . -printf '%y %p\n' | LC_ALL=C sort && find . -type f -print0 | LC_ALL=C sort -z |
      xargs -0 -r sha256sum) | sha256sum | cut -c1-16
  else
    sha256sum <"$1" | cut -c1-16
  fi
}
# Paths as the reader of the report and the table sees them.
shown() { sed -e "s|$tmp|\$TMP|g" -e "s|$build|\$BUILD|g" -e "s|$src|\$SRC|g"; }
md_cell() { shown | sed -e 's/|/\\|/g' -e 's/`/'"'"'/g' | awk 'NR <= 8 { printf "%s%s", (NR > 1 ? "<br>" : ""), $0 }
  END { if (NR > 8) printf "<br>... (%d lines in all)", NR }'; }
stderr_ok() {  # stderr_ok PROGRAM 'SUB1|SUB2|...': one line, "PROGRAM: ", every substring; else $why says
  local prog=$1 sub lines
  why=""
  lines=$(wc -l <"$tmp/err")
  [ "$lines" = 1 ] || why+="$lines lines, "
  [ "$(head -c $((${#prog} + 2)) "$tmp/err")" = "$prog: " ] || why+="not starting '$prog: ', "
  local IFS='|'
  for sub in $2; do grep -qF -- "$sub" "$tmp/err" || why+="no '$sub', "; done
  why=${why%, }
  [ -z "$why" ]
}
# x COMMAND...: runs it, recording it for the report (row helpers run their command through x).
x() { printf ' %q' "$@" >"$tmp/cmd"; "$@"; }
# row PROGRAM CLASS GIVEN 'SUB1|SUB2' [WATCHED...] -- COMMAND...
# Runs COMMAND in the row's scratch directory $R and checks (1)-(3); WATCHED are paths outside $R that
# must be unchanged too (an input named as an output, a previous output).
row() {
  local prog=$1 class=$2 given=$3 expect=$4
  shift 4
  local -a watched=("$R")
  while [ "$1" != "--" ]; do watched+=("$1"); shift; done
  shift
  local -a before=() w
  for w in "${watched[@]}"; do before+=("$(tree_sum "$w")"); done
  rm -f "$tmp/cmd"
  (cd "$R" && run "$@")
  local cmd
  if [ -s "$tmp/cmd" ]; then cmd=$(cat "$tmp/cmd"); else cmd=$(printf ' %q' "$@"); fi
  local code changed="" i
  code=$(cat "$tmp/rc")
  for i in "${!watched[@]}"; do
    [ "$(tree_sum "${watched[$i]}")" = "${before[$i]}" ] || changed+=" ${watched[$i]}"
  done
  local status="" e1=0 e2=0 e3=0
  rc 2 || { e1=1; status+="exit $code; "; }
  stderr_ok "$prog" "$expect" || { e2=1; status+="stderr: $why; "; }
  [ -z "$changed" ] || { e3=1; status+="output changed:$changed; "; }
  check "row $n ($prog, $class): exit 2" test $e1 = 0
  check "row $n ($prog, $class): one line '$prog: ...' with '$expect'" test $e2 = 0
  check "row $n ($prog, $class): no partial output" test $e3 = 0
  if [ -n "$status" ]; then
    {
      echo "row $n: $prog: $class: $given"
      echo "  failed: ${status%; }"
      echo "  command (in \$TMP/r$n):$cmd"
      echo "  expected in stderr: $expect"
      echo "  exit code: $code"
      echo "  stderr ($(wc -l <"$tmp/err") lines):"
      sed 's/^/    | /' "$tmp/err"
      echo
    } | shown | tee -a "$failures"
  fi
  status=${status%; }
  printf '| %d | %s | %s | %s | %s | %s | %s | %s |\n' "$n" "$prog" "$class" "$(printf %s "$given" | md_cell)" \
    "$(printf %s "$expect" | sed 's/|/, /g' | md_cell)" "$code" "$(md_cell <"$tmp/err")" "$(printf %s "${status:-ok}" | md_cell)" >>"$rows_md"
}
# A control: a valid input that must run (so each row's mutation is its only fault).
control() {  # control NAME COMMAND...
  local name=$1 ok=0
  shift
  run "$@"
  rc 0 || { ok=1; echo "  stderr:"; shown <"$tmp/err" | sed 's/^/    | /'; }
  check "control: $name" test $ok = 0
}

# ---------------------------------------------------------------------------------------------------------
# Shared inputs.
# A pure-python PNG reader/writer (8/16-bit grey; the renderer's frames are PNG with filters).
cat >"$tmp/png.py" <<'PY'
import sys, zlib, struct
import numpy as np

def read_png(path):
    data = open(path, 'rb').read()
    assert data[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
    pos, idat, hdr = 8, b'', None
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b'IHDR': hdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT': idat += body
        elif kind == b'IEND': break
    w, h, depth, colour, _, _, interlace = hdr
    assert colour == 0 and interlace == 0 and depth in (8, 16), hdr
    bpp = depth // 8
    stride = w * bpp
    raw = zlib.decompress(idat)
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.int32)
    for r in range(h):
        f = raw[r * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, r * (stride + 1) + 1).astype(np.int32)
        if f == 0: cur = line
        elif f == 2: cur = (line + prev) & 255
        else:
            cur = line.copy()
            for i in range(stride):
                a = cur[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                if f == 1: pred = a
                elif f == 3: pred = (a + b) >> 1
                else:
                    p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[i] = (cur[i] + pred) & 255
        out[r] = cur
        prev = cur
    if depth == 16:
        return out.view('>u2').reshape(h, w).astype(np.uint16)
    return out.reshape(h, w)

def write_png(path, img, rgb=False):
    img = np.asarray(img)
    h = img.shape[0]
    w = img.shape[1]
    depth = 16 if img.dtype == np.uint16 else 8
    if rgb and img.ndim == 2: img = np.stack([img] * 3, axis=-1)
    body = img.astype('>u2').tobytes() if depth == 16 else img.astype(np.uint8).tobytes()
    stride = len(body) // h
    raw = b''.join(b'\x00' + body[r * stride:(r + 1) * stride] for r in range(h))
    def chunk(kind, data):
        return struct.pack('>I', len(data)) + kind + data + struct.pack('>I', zlib.crc32(kind + data) & 0xffffffff)
    png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, depth, 2 if rgb else 0, 0, 0, 0))
    png += chunk(b'IDAT', zlib.compress(raw, 6)) + chunk(b'IEND', b'')
    open(path, 'wb').write(png)

cmd, args = sys.argv[1], sys.argv[2:]
if cmd == 'const':    # const OUT W H DEPTH VALUE: a uniform frame
    w, h, d, v = map(int, args[1:5])
    write_png(args[0], np.full((h, w), v, np.uint16 if d == 16 else np.uint8))
elif cmd == 'crop':   # crop IN OUT ROW0 ROWS: rows [ROW0, ROW0 + ROWS) of IN
    write_png(args[1], read_png(args[0])[int(args[2]):int(args[2]) + int(args[3])])
elif cmd == 'rgb':    # rgb IN OUT: the same picture as an RGB PNG
    write_png(args[1], read_png(args[0]), rgb=True)
elif cmd == 'scale':  # scale IN OUT FACTOR: grey levels x FACTOR, clipped at the depth's full scale
    a = read_png(args[0]); top = 65535 if a.dtype == np.uint16 else 255
    write_png(args[1], np.clip(a.astype(np.float64) * float(args[2]), 0, top).astype(a.dtype))
elif cmd == 'to8':    # to8 IN OUT DIVISOR: the 16-bit frame / DIVISOR as an 8-bit frame (with its contrast)
    a = read_png(args[0]).astype(np.float64) / float(args[2])
    write_png(args[1], np.clip(a, 0, 255).astype(np.uint8))
elif cmd == 'copy':   # copy IN OUT: decoded and re-encoded (the control of this writer)
    write_png(args[1], read_png(args[0]))
PY
png() { "$py" "$tmp/png.py" "$@"; }

# Fit inputs: a small valid CSV (J, mu, phi; sqrt(J) law), the bundled profiles.
good_csv=$tmp/good.csv
"$py" - "$good_csv" <<'PY'
import sys, math
with open(sys.argv[1], 'w') as f:
    f.write('J,mu,phi\n')
    for k in range(24):
        J = 10 ** (-5 + 3 * k / 23)
        f.write('%.17g,%.17g,%.17g\n' % (J, 0.3 + 1.5 * math.sqrt(J) + 0.002 * math.sin(7 * k),
                                         0.585 - 0.5 * math.sqrt(J) + 0.001 * math.cos(5 * k)))
PY
prof_h5=$src/datasets/rheology/boyer_bed_a.h5 prof_csv=$src/datasets/rheology/boyer_bed_a.csv
bed_h5=$src/datasets/scenes/bed_reduced.h5
control "fit-rheology on the valid CSV" "$fit" "$good_csv" --out "$tmp/good_fit.json" --bootstrap 20

# Frames: a small valid run (16-bit PNG, 256 x 400, 2 bursts of 2), a taller set, a set without bed; the
# valid run re-encoded by the test's PNG writer and as 8-bit frames (grey levels / 8) must reconstruct.
"$ren" --out "$tmp/fr" --bursts 2 --frames-per-burst 2 --width 256 --height 400 --format png >/dev/null
"$ren" --out "$tmp/fr_tall" --bursts 2 --frames-per-burst 2 --width 256 --height 800 --format png >/dev/null
"$ren" --out "$tmp/fr_top" --bursts 2 --frames-per-burst 2 --width 256 --height 200 --format png >/dev/null
fr=$tmp/fr meta=$tmp/fr/experiment.toml
control "reconstruct-images on the rendered frames" "$rec" --frames "$fr" --meta "$meta" --out "$tmp/good.h5"
mkdir -p "$tmp/fr_py"
cp "$meta" "$tmp/fr_py/"
for f in "$fr"/frame_*.png; do png copy "$f" "$tmp/fr_py/$(basename "$f")"; done
control "reconstruct-images on frames re-encoded by the test's PNG writer" "$rec" --frames "$tmp/fr_py" --meta "$meta" --out "$tmp/good_py.h5"
mkdir -p "$tmp/fr_8"
cp "$meta" "$tmp/fr_8/"
for f in "$fr"/frame_*.png; do png to8 "$f" "$tmp/fr_8/$(basename "$f")" 8; done
control "reconstruct-images on the 8-bit twin of the frames" "$rec" --frames "$tmp/fr_8" --meta "$meta" --out "$tmp/good_8.h5"
frames_copy() { cp "$fr"/frame_*.png "$meta" "$1/"; }  # the valid run in $1
exp_mut() { sed "$1" "$meta" >"$R/exp.toml"; }       # exp_mut SED: experiment.toml mutated, as $R/exp.toml

# Scenes: couette (flow, N_z = 4) stopped after 2 steps; the resting bed after 1 step; a checkpoint.
sed 's/^end_time_s = .*/end_time_s = 1.0/' "$src/datasets/scenes/couette.toml" >"$tmp/couette.toml"
sed 's/^max_steps = .*/max_steps = 1/' "$src/datasets/scenes/bed_reduced_rest.toml" >"$tmp/rest.toml"
cp "$bed_h5" "$tmp/bed_reduced.h5"
control "run-dns on the short couette scene" "$dns" "$tmp/couette.toml" --out "$tmp/ck"
control "run-dns on the one-step resting bed" "$dns" "$tmp/rest.toml" --out "$tmp/ck_rest"
ck=$tmp/ck/checkpoint.h5
scene_mut() { sed "$1" "$tmp/couette.toml" >"$R/scene.toml"; }  # scene_mut SED: $R/scene.toml
dem_mut() { sed "$1" "$tmp/rest.toml" >"$R/scene.toml"; cp "$bed_h5" "$R/bed_reduced.h5"; }
garbage() {  # garbage FILE [BYTES]: random bytes, the same on every run (seeded by the row number)
  "$py" -c "import random, sys; random.seed($n); sys.stdout.buffer.write(random.randbytes(${2:-3000}))" >"$1"
}

# ---------------------------------------------------------------------------------------------------------
# fit-rheology
F=fit-rheology
new_row; row $F "missing file" "a profile that does not exist" "absent.h5" -- "$fit" "$R/absent.h5" --out "$R/o.json"
new_row; : >"$R/empty.csv"
row $F "empty file" "an empty .csv" "empty.csv" -- "$fit" "$R/empty.csv" --out "$R/o.json"
new_row; : >"$R/empty.h5"
row $F "empty file" "an empty .h5" "empty.h5" -- "$fit" "$R/empty.h5" --out "$R/o.json"
new_row; garbage "$R/garbage.h5"
row $F "garbage file" "3000 random bytes named .h5" "garbage.h5" -- "$fit" "$R/garbage.h5" --out "$R/o.json"
new_row; garbage "$R/garbage.csv"
row $F "garbage file" "3000 random bytes named .csv" "garbage.csv" -- "$fit" "$R/garbage.csv" --out "$R/o.json"
new_row; head -c 4000 "$prof_h5" >"$R/trunc.h5"
row $F "truncated file" "the first 4000 bytes of boyer_bed_a.h5" "trunc.h5" -- "$fit" "$R/trunc.h5" --out "$R/o.json"
new_row; head -c 120 "$prof_csv" >"$R/trunc.csv"
row $F "truncated file" "the first 120 bytes of boyer_bed_a.csv (inside the comment lines)" "trunc.csv" -- \
  "$fit" "$R/trunc.csv" --out "$R/o.json"
new_row; printf 'x,y,z\n1,2,3\n4,5,6\n' >"$R/cols.csv"
row $F "wrong-schema file" "a CSV with columns x,y,z" "cols.csv|'J'" -- "$fit" "$R/cols.csv" --out "$R/o.json"
new_row; printf 'J,mu,phi\n1e-4,0.31,0.58\n2e-4,abc,0.57\n' >"$R/num.csv"
row $F "wrong type" "a CSV cell 'abc' in column mu" "num.csv|mu" -- "$fit" "$R/num.csv" --out "$R/o.json"
new_row; printf 'J,mu,phi\n1e-4,0.31,0.58\n2e-4,0.32\n' >"$R/short.csv"
row $F "truncated file" "a CSV row with 2 of 3 cells" "short.csv" -- "$fit" "$R/short.csv" --out "$R/o.json"
new_row
row $F "wrong-schema file" "a particle snapshot (bed_reduced.h5) as a profile" "bed_reduced.h5|profile" -- \
  "$fit" "$bed_h5" --out "$R/o.json"
new_row
row $F "wrong-schema file" "experiment.toml as a profile" "experiment.toml" -- "$fit" "$meta" --out "$R/o.json"
new_row; mkdir "$R/dir.h5"
row $F "wrong-schema file" "a directory as a profile" "dir.h5" -- "$fit" "$R/dir.h5" --out "$R/o.json"
new_row; cp "$prof_h5" "$R/v99.h5"; "$py" -c "import h5py,sys; h5py.File(sys.argv[1],'a').attrs['schema_version']=99" "$R/v99.h5"
row $F "wrong-schema file" "a profile .h5 with schema_version = 99" "v99.h5|schema_version" -- "$fit" "$R/v99.h5" --out "$R/o.json"
new_row; cp "$prof_h5" "$R/nomu.h5"; "$py" -c "import h5py,sys; del h5py.File(sys.argv[1],'a')['profile/mu']" "$R/nomu.h5"
row $F "missing key" "a profile .h5 without /profile/mu" "nomu.h5|mu" -- "$fit" "$R/nomu.h5" --out "$R/o.json"
new_row; cp "$prof_h5" "$R/len.h5"
"$py" -c "
import h5py,sys
f=h5py.File(sys.argv[1],'a'); d=f['profile/phi'][:]; u=dict(f['profile/phi'].attrs); del f['profile/phi']
f['profile/phi']=d[:-3]
for k,v in u.items(): f['profile/phi'].attrs[k]=v" "$R/len.h5"
row $F "wrong-schema file" "a profile .h5 whose phi is 3 rows short" "len.h5|phi" -- "$fit" "$R/len.h5" --out "$R/o.json"
new_row; cp "$prof_h5" "$R/str.h5"
"$py" -c "
import h5py,sys
f=h5py.File(sys.argv[1],'a'); n=len(f['profile/J']); u=dict(f['profile/J'].attrs); del f['profile/J']
f['profile/J']=['x']*n
for k,v in u.items(): f['profile/J'].attrs[k]=v" "$R/str.h5"
row $F "wrong type" "a profile .h5 whose J dataset holds strings" "str.h5|J" -- "$fit" "$R/str.h5" --out "$R/o.json"
new_row
row $F "option out of range" "--block-length -1" "--block-length" -- "$fit" "$good_csv" --out "$R/o.json" --block-length -1
new_row
row $F "option out of range" "--jamming-ratio 2" "--jamming-ratio" -- "$fit" "$good_csv" --out "$R/o.json" --jamming-ratio 2
new_row
row $F "option out of range" "--j-max 0" "--j-max" -- "$fit" "$good_csv" --out "$R/o.json" --j-max 0
new_row
row $F "non-finite option" "--j-max inf" "--j-max" -- "$fit" "$good_csv" --out "$R/o.json" --j-max inf
new_row
row $F "non-finite option" "--j-max nan" "--j-max" -- "$fit" "$good_csv" --out "$R/o.json" --j-max nan
new_row
row $F "option out of range" "--j-max 1e300 (every point below J_max: allowed) with --sensitivity -1e-3" "--sensitivity" -- \
  "$fit" "$good_csv" --out "$R/o.json" --j-max 1e300 --sensitivity -1e-3
new_row
row $F "option out of range" "--bootstrap 0" "--bootstrap" -- "$fit" "$good_csv" --out "$R/o.json" --bootstrap 0
new_row
row $F "wrong type" "--j-max abc" "--j-max" -- "$fit" "$good_csv" --out "$R/o.json" --j-max abc
new_row
row $F "option out of range" "--loss huber --loss-scale -1" "--loss-scale" -- "$fit" "$good_csv" --out "$R/o.json" --loss huber --loss-scale -1
new_row
row $F "option out of range" "--threads -1" "--threads" -- "$fit" "$good_csv" --out "$R/o.json" --threads -1
new_row
row $F "unknown option value" "--scheme blocks" "blocks" -- "$fit" "$good_csv" --out "$R/o.json" --scheme blocks
new_row
row $F "unknown option" "--jmax 1e-2 (misspelled --j-max)" "--jmax" -- "$fit" "$good_csv" --out "$R/o.json" --jmax 1e-2
new_row
row $F "unknown key" "--fix-boyer mu9=1" "mu9" -- "$fit" "$good_csv" --out "$R/o.json" --fix-boyer mu9=1 --bootstrap 20
new_row
row $F "missing option" "no --out" "--out" -- "$fit" "$good_csv"
new_row; cp "$good_csv" "$R/in.csv"
row $F "output equal to an input" "fit-rheology in.csv --out in.csv" "--out|in.csv" -- "$fit" "$R/in.csv" --out "$R/in.csv"
new_row; cp "$good_csv" "$R/in.csv"; ln -s in.csv "$R/link.json"
row $F "output equal to an input" "--out a symbolic link to the input" "--out|link.json" -- "$fit" "$R/in.csv" --out "$R/link.json"
new_row; : >"$R/file"
row $F "unwritable output" "--out under a regular file" "--out|file" -- "$fit" "$good_csv" --out "$R/file/o.json"
new_row; mkdir "$R/o.json"
row $F "unwritable output" "--out an existing directory" "--out|o.json" -- "$fit" "$good_csv" --out "$R/o.json"
new_row; : >"$R/plots"
row $F "unwritable output" "--plots a regular file" "--plots|plots" -- "$fit" "$good_csv" --out "$R/o.json" --plots "$R/plots"
new_row
row $F "unwritable output" "--plots equal to --out" "--plots" -- "$fit" "$good_csv" --out "$R/o.json" --plots "$R/o.json"
new_row; cp "$tmp/good_fit.json" "$R/prev.json"; printf 'J,mu,phi\n0.05,0.8,0.4\n0.2,1.2,0.3\n' >"$R/high.csv"
row $F "bad data, previous output kept" "no point below J_max, --out an existing fit.json" "J_max|0.05" -- \
  "$fit" "$R/high.csv" --out "$R/prev.json"
new_row; printf 'J,mu,phi\n0,0.6,0.6\n0,0.61,0.6\n0,0.62,0.59\n' >"$R/static.csv"
row $F "bad data" "every row J = 0 (a static bed)" "static.csv|J_max" -- "$fit" "$R/static.csv" --out "$R/o.json"
new_row; printf 'J,mu,phi,static_bed\n1e-5,0.3,0.58,1\n2e-5,0.31,0.58,1\n' >"$R/all_static.csv"
row $F "bad data" "every row flagged static_bed (the image method's bed at rest)" "all_static.csv|static_bed" -- \
  "$fit" "$R/all_static.csv" --out "$R/o.json"
new_row; printf 'J,mu,phi\nnan,0.3,0.5\ninf,0.3,0.5\n1e-3,inf,0.5\n' >"$R/nonfinite.csv"
row $F "non-finite values" "every row has nan or inf" "nonfinite.csv" -- "$fit" "$R/nonfinite.csv" --out "$R/o.json"
new_row; sed -e '1!s/,\([0-9.e-]*\)$/,-\1/' "$good_csv" >"$R/negphi.csv"
row $F "negative values" "every phi negative (-0.585 + ...): phi_c < 0 is nonsense" "negphi.csv|phi" -- \
  "$fit" "$R/negphi.csv" --out "$R/o.json" --bootstrap 20
new_row; printf 'J,mu,phi\n5e-324,0.30,0.58\n5e-324,0.31,0.581\n5e-324,0.32,0.579\n5e-324,0.305,0.5805\n' >"$R/subnormal.csv"
row $F "subnormal values" "every row J = 5e-324 (no spread in sqrt(J))" "subnormal.csv|J" -- \
  "$fit" "$R/subnormal.csv" --out "$R/o.json" --bootstrap 20
new_row; printf 'J,mu,phi\n1e-4,1e300,0.58\n2e-4,1e300,0.57\n3e-4,1e300,0.56\n' >"$R/huge.csv"
row $F "out-of-range values" "mu = 1e300 in every row" "huge.csv|mu" -- "$fit" "$R/huge.csv" --out "$R/o.json" --bootstrap 20

# ---------------------------------------------------------------------------------------------------------
# reconstruct-images: experiment.toml
F=reconstruct-images
recx() { x "$rec" --frames "$fr" --meta "$R/exp.toml" --out "$R/o.h5" --csv "$R/o.csv" --summary "$R/o.json" "$@"; }
new_row; exp_mut '/^mm_per_pixel/d'
row $F "missing key" "experiment.toml without camera.mm_per_pixel" "exp.toml|camera.mm_per_pixel" -- recx
new_row; exp_mut '/^\[particles\]/,/^phi_c_stderr/d'
row $F "missing key" "experiment.toml without the [particles] table" "exp.toml|particles" -- recx
new_row; exp_mut 's/^\[camera\]/[camera]\nexposure_s = 0.001/'
row $F "unknown key" "camera.exposure_s (not a key)" "exp.toml|camera.exposure_s" -- recx
new_row; exp_mut 's/^piv_mode/piv_mod/'
row $F "misspelled key" "processing.piv_mod" "exp.toml|processing.piv_mod|did you mean 'piv_mode'" -- recx
new_row; exp_mut 's/^\[fluid\]/[fluids]/'
row $F "misspelled key" "table [fluids]" "exp.toml|fluids|did you mean 'fluid'" -- recx
new_row; exp_mut 's/^mm_per_pixel = .*/mm_per_pixel = "0.029"/'
row $F "wrong type" "camera.mm_per_pixel = \"0.029\" (a string)" "exp.toml|camera.mm_per_pixel" -- recx
new_row; exp_mut 's/^frames_per_average = .*/frames_per_average = 2.5/'
row $F "wrong type" "processing.frames_per_average = 2.5" "exp.toml|processing.frames_per_average" -- recx
new_row; exp_mut 's/^side_wall_correction = .*/side_wall_correction = "no"/'
row $F "wrong type" "processing.side_wall_correction = \"no\"" "exp.toml|processing.side_wall_correction" -- recx
new_row; exp_mut 's/^flow_rate_m3_s = .*/flow_rate_m3_s = 1e300/'
row $F "out-of-range value" "fluid.flow_rate_m3_s = 1e300" "exp.toml|fluid.flow_rate_m3_s" -- recx
new_row; exp_mut 's/^mm_per_pixel = .*/mm_per_pixel = 1e300/'
row $F "out-of-range value" "camera.mm_per_pixel = 1e300" "exp.toml|camera.mm_per_pixel" -- recx
new_row; exp_mut 's/^mm_per_pixel = .*/mm_per_pixel = inf/'
row $F "non-finite value" "camera.mm_per_pixel = inf" "exp.toml|camera.mm_per_pixel" -- recx
new_row; exp_mut 's/^viscosity_pa_s = .*/viscosity_pa_s = nan/'
row $F "non-finite value" "fluid.viscosity_pa_s = nan" "exp.toml|fluid.viscosity_pa_s" -- recx
new_row; exp_mut 's/^y_zero_row = .*/y_zero_row = -inf/'
row $F "non-finite value" "camera.y_zero_row = -inf" "exp.toml|camera.y_zero_row" -- recx
new_row; exp_mut 's/^diameter_m = .*/diameter_m = 0.0/'
row $F "zero value" "particles.diameter_m = 0" "exp.toml|particles.diameter_m" -- recx
new_row; exp_mut 's/^frame_interval_s = .*/frame_interval_s = -0.05/'
row $F "negative value" "camera.frame_interval_s = -0.05" "exp.toml|camera.frame_interval_s" -- recx
new_row; exp_mut 's/^height_m = .*/height_m = 1e300/'
row $F "out-of-range value" "channel.height_m = 1e300" "exp.toml|channel.height_m" -- recx
new_row; exp_mut 's/^piv_overlap = .*/piv_overlap = 1.0/'
row $F "out-of-range value" "processing.piv_overlap = 1" "exp.toml|processing.piv_overlap" -- recx
new_row; exp_mut 's/^camera_gamma = .*/camera_gamma = 9.0/'
row $F "out-of-range value" "processing.camera_gamma = 9" "exp.toml|processing.camera_gamma" -- recx
new_row; exp_mut 's/^sensor_full_scale = .*/sensor_full_scale = 1e6/'
row $F "out-of-range value" "processing.sensor_full_scale = 1e6" "exp.toml|processing.sensor_full_scale" -- recx
new_row; exp_mut 's/^dark_level = .*/dark_level = -20.0/'
row $F "negative value" "processing.dark_level = -20" "exp.toml|processing.dark_level" -- recx
new_row; exp_mut 's/^frames_per_average = .*/frames_per_average = 0/'
row $F "zero value" "processing.frames_per_average = 0" "exp.toml|processing.frames_per_average" -- recx
new_row; exp_mut 's/^piv_mode = .*/piv_mode = "turbo"/'
row $F "unknown value" "processing.piv_mode = \"turbo\"" "exp.toml|processing.piv_mode" -- recx
new_row; exp_mut 's/^x//'
row $F "malformed override" "--set processing.fluid_model (no value)" "--set|table.key=value" -- recx --set processing.fluid_model
new_row; exp_mut 's/^static_strain = .*/static_strain = 0.01\nobservation_s = -1.0/'
row $F "negative value" "processing.observation_s = -1" "exp.toml|processing.observation_s" -- recx
new_row; exp_mut 's/^fluid_model = .*/fluid_model = "brinkman"/'
row $F "unknown value" "processing.fluid_model = \"brinkman\"" "exp.toml|processing.fluid_model|drag-coupled" -- recx
new_row; exp_mut 's/^fluid_model = .*/fluid_model = "drag-coupled"/; s/^drag_cells_per_d_p = .*/drag_cells_per_d_p = 1/'
row $F "out of range" "processing.drag_cells_per_d_p = 1" "exp.toml|processing.drag_cells_per_d_p" -- recx
new_row; exp_mut 's/^piv_deform = .*/piv_deform = true/'
row $F "conflicting keys" "processing.piv_deform = true with piv_mode = \"ensemble\"" "exp.toml|processing.piv_deform" -- recx
new_row; exp_mut 's/^piv_max_lag = .*/piv_max_lag = 9/; s/^piv_mode = .*/piv_mode = "instantaneous"/'
row $F "conflicting keys" "processing.piv_max_lag = 9 with piv_mode = \"instantaneous\"" "exp.toml|processing.piv_max_lag" -- recx
new_row; exp_mut 's/^piv_max_lag = .*/piv_max_lag = 0/'
row $F "out of range" "processing.piv_max_lag = 0" "exp.toml|processing.piv_max_lag" -- recx
new_row; exp_mut 's/^mm_per_pixel = .*/mm_per_pixel = = 0.029/'
row $F "TOML syntax error" "mm_per_pixel = = 0.029" "exp.toml|line 2" -- recx
new_row; exp_mut 's/^\[channel\]/[channel/'
row $F "TOML syntax error" "an unclosed table header [channel" "exp.toml|line 6" -- recx
new_row; : >"$R/exp.toml"
row $F "empty file" "an empty experiment.toml" "exp.toml|camera" -- recx
new_row; head -c 100 "$meta" >"$R/exp.toml"
row $F "truncated file" "the first 100 bytes of experiment.toml" "exp.toml" -- recx
new_row; garbage "$R/exp.toml" 2000
row $F "garbage file" "2000 random bytes as experiment.toml" "exp.toml" -- recx
new_row; exp_mut 's/^\[fluid\]/[fluid]\nvelocity_profile = "uf.csv"/'; printf 'a,b\n0.06,0.01\n0.062,0.012\n' >"$R/uf.csv"
row $F "wrong-schema file" "fluid.velocity_profile: a CSV with columns a,b" "uf.csv|y_m" -- recx
new_row; exp_mut 's/^\[processing\]/[processing]\nmask_image = "mask.png"/'; garbage "$R/mask.png" 500
row $F "corrupt frame" "processing.mask_image: 500 random bytes named .png" "mask.png" -- recx
new_row; exp_mut 's/^\[processing\]/[processing]\nmask_image = "mask.png"/'; png const "$R/mask.png" 100 100 8 255
row $F "mixed frame sizes" "processing.mask_image: 100 x 100 for 256 x 400 frames" "mask.png|mask_image" -- recx

# reconstruct-images: frames
rec_r() { x "$rec" --frames "$R/f" --meta "$meta" --out "$R/o.h5" --csv "$R/o.csv" --summary "$R/o.json"; }
new_row; mkdir "$R/f"; frames_copy "$R/f"; garbage "$R/f/frame_001_00.png" 5000
row $F "corrupt frame" "frame_001_00.png: 5000 random bytes" "frame_001_00.png" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; head -c 20000 "$fr/frame_001_01.png" >"$R/f/frame_001_01.png"
row $F "truncated frame" "frame_001_01.png: its first 20000 bytes" "frame_001_01.png" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; : >"$R/f/frame_000_01.png"
row $F "empty frame" "frame_000_01.png: 0 bytes" "frame_000_01.png" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; cp "$tmp/fr_tall/frame_001_00.png" "$R/f/frame_001_00.png"
row $F "mixed frame sizes" "frame_001_00.png 256 x 800 among 256 x 400 frames" "frame_001_00.png" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; png to8 "$fr/frame_001_01.png" "$R/f/frame_001_01.png" 8
row $F "mixed bit depths" "frame_001_01.png 8-bit (the 16-bit frame / 8) among 16-bit frames" "frame_001_01.png|bit" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; png scale "$fr/frame_001_00.png" "$R/f/frame_001_00.png" 60
row $F "saturated frame" "frame_001_00.png over-exposed: grey levels x 60, clipped at 65535 (16-bit full scale)" \
  "frame_001_00.png|saturat" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; for f in "$R"/f/frame_*.png; do png scale "$f" "$f" 60; done
row $F "saturated frame" "every frame over-exposed: grey levels x 60, clipped at 65535" "frame_000_00.png|saturat" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; for f in "$R"/f/frame_*.png; do png const "$f" 256 400 16 65535; done
row $F "saturated frame" "every frame blank at full scale: every pixel 65535" "frame_000_00.png|pixels" -- rec_r
new_row; mkdir "$R/f"; frames_copy "$R/f"; png rgb "$fr/frame_000_00.png" "$R/f/frame_000_00.png"
row $F "wrong-schema frame" "frame_000_00.png as an RGB PNG" "frame_000_00.png" -- rec_r
new_row; mkdir "$R/f"; cp "$meta" "$R/f/"
row $F "zero frames" "a frame directory with experiment.toml only" "f|frames" -- rec_r
new_row; mkdir "$R/f"; cp "$meta" "$R/f/"; cp "$fr/frame_000_00.png" "$R/f/"
row $F "zero frames" "one frame for frames_per_average = 2 (no complete burst)" "frames_per_average" -- rec_r
new_row; : >"$R/f"
row $F "wrong-schema file" "--frames a regular file" "--frames|f" -- rec_r
new_row; mkdir "$R/f"; cp "$meta" "$R/f/"
for f in "$tmp"/fr_tall/frame_*.png; do png crop "$f" "$R/f/$(basename "$f")" 400 400; done
row $F "bed filling the frame" "frames showing only bed (rows 400-800 of an 800-row render)" "interface" -- rec_r
new_row; mkdir "$R/f"; cp "$tmp"/fr_top/frame_*.png "$meta" "$R/f/"
row $F "no bed in the frame" "200-row frames (clear fluid only)" "interface" -- rec_r

# reconstruct-images: outputs
new_row; frames_copy "$R"
row $F "output equal to an input" "--out equal to --meta" "--out|experiment.toml" -- \
  "$rec" --frames "$R" --meta "$R/experiment.toml" --out "$R/experiment.toml"
new_row
row $F "output equal to an input" "--csv equal to --out" "--csv|o.h5" -- \
  "$rec" --frames "$fr" --meta "$meta" --out "$R/o.h5" --csv "$R/o.h5"
new_row; frames_copy "$R"
row $F "output equal to an input" "--summary equal to a frame" "--summary|frame_000_01.png" -- \
  "$rec" --frames "$R" --meta "$R/experiment.toml" --out "$R/o.h5" --summary "$R/frame_000_01.png"
new_row; : >"$R/file"
row $F "unwritable output" "--out under a regular file" "--out|file" -- "$rec" --frames "$fr" --meta "$meta" --out "$R/file/o.h5"
new_row; mkdir "$R/o.h5"
row $F "unwritable output" "--out an existing directory" "--out|o.h5" -- "$rec" --frames "$fr" --meta "$meta" --out "$R/o.h5"
new_row; : >"$R/plots"
row $F "unwritable output" "--plots a regular file" "--plots|plots" -- "$rec" --frames "$fr" --meta "$meta" --out "$R/o.h5" --plots "$R/plots"
new_row; cp "$tmp/good.h5" "$R/prev.h5"; mkdir "$R/f"; frames_copy "$R/f"; garbage "$R/f/frame_000_00.png" 3000
row $F "corrupt frame, previous output kept" "garbage frame_000_00.png, --out an existing profile" "frame_000_00.png" -- \
  "$rec" --frames "$R/f" --meta "$meta" --out "$R/prev.h5"
new_row
row $F "missing option" "no --meta" "--meta" -- "$rec" --frames "$fr" --out "$R/o.h5"
new_row; printf '[[run]]\nname = "a"\nframes = "%s"\n[[run]]\nname = "a"\nframes = "%s"\n' "$fr" "$fr" >"$R/m.toml"
row $F "duplicate name" "a --manifest with two runs named a" "m.toml|run[2].name" -- "$rec" --manifest "$R/m.toml" --out-dir "$R/od"
new_row; printf '[[run]]\nname = "a/b"\nframes = "%s"\n' "$fr" >"$R/m.toml"
row $F "wrong type" "a --manifest run named a/b (not a file stem)" "m.toml|run[1].name" -- "$rec" --manifest "$R/m.toml" --out-dir "$R/od"
new_row; printf '[[run]]\nname = "a"\nframes = "nowhere"\n' >"$R/m.toml"
row $F "missing file" "a --manifest run whose frames do not exist" "m.toml|run[1].frames" -- "$rec" --manifest "$R/m.toml" --out-dir "$R/od"
new_row; printf 'title = "x"\n' >"$R/m.toml"
row $F "missing key" "a --manifest without [[run]]" "m.toml|title" -- "$rec" --manifest "$R/m.toml" --out-dir "$R/od"
new_row
row $F "missing option" "--manifest without --out-dir" "--out-dir" -- "$rec" --manifest "$R/m.toml"

# ---------------------------------------------------------------------------------------------------------
# render-frames
F=render-frames
# renx [OPTION [VALUE]]...: the small valid render into $R/o, with these options replacing its own (CLI11
# refuses an option given twice).
renx() {
  local -A o=([--out]="$R/o" [--bursts]=2 [--frames-per-burst]=2 [--width]=256 [--height]=400 [--format]=png)
  local -a flags=() args=()
  while [ $# -gt 0 ]; do
    if [ $# -ge 2 ] && [ "${2#--}" = "$2" ]; then o[$1]=$2; shift 2; else flags+=("$1"); shift; fi
  done
  local k
  for k in "${!o[@]}"; do args+=("$k" "${o[$k]}"); done
  x "$ren" "${args[@]}" "${flags[@]}"
}
new_row; row $F "option out of range" "--bursts 0" "--bursts" -- renx --bursts 0
new_row; row $F "option out of range" "--frames-per-burst 1" "--frames-per-burst" -- renx --frames-per-burst 1
new_row; row $F "negative value" "--width -5" "--width" -- renx --width -5
new_row; row $F "zero value" "--height 0" "--height" -- renx --height 0
new_row; row $F "negative value" "--noise-read -1" "--noise-read" -- renx --noise-read -1
new_row; row $F "non-finite value" "--noise-read nan" "--noise-read" -- renx --noise-read nan
new_row; row $F "non-finite value" "--blur inf" "--blur" -- renx --blur inf
new_row; row $F "zero value" "--y0 0" "--y0" -- renx --y0 0
new_row; row $F "non-finite value" "--y0 nan" "--y0" -- renx --y0 nan
new_row; row $F "negative value" "--gain -1" "--gain" -- renx --gain -1
new_row; row $F "out-of-range value" "--drift 5" "--drift" -- renx --drift 5
new_row; row $F "out-of-range value" "--gamma 0.1" "--gamma" -- renx --gamma 0.1
new_row; row $F "out-of-range value" "--illumination-x 1.5" "--illumination-x" -- renx --illumination-x 1.5
new_row; row $F "negative value" "--dark-level -3" "--dark-level" -- renx --dark-level -3
new_row; row $F "option out of range" "--sensor-bits 4" "--sensor-bits" -- renx --sensor-bits 4
new_row; row $F "negative value" "--bead-contrast-spread -0.1" "--bead-contrast-spread" -- renx --bead-contrast-spread -0.1
new_row; row $F "unknown option value" "--format jpg" "jpg" -- renx --format jpg
new_row; row $F "option out of range" "--bit-depth 12" "--bit-depth" -- renx --bit-depth 12
new_row; row $F "wrong type" "--bursts two" "--bursts" -- renx --bursts two
new_row; row $F "wrong type" "--seed -1" "--seed" -- renx --seed -1
new_row; row $F "unknown option value" "--preset run3" "run3" -- renx --preset run3
new_row; row $F "unknown option" "--frames 4 (not an option)" "--frames" -- renx --frames 4
new_row; row $F "missing option" "no --out" "--out" -- "$ren" --bursts 2
new_row
row $F "wrong-schema file" "--snapshot a Profile .h5 (boyer_bed_a.h5)" "boyer_bed_a.h5" -- renx --snapshot "$prof_h5"
new_row; garbage "$R/snap.h5"
row $F "garbage file" "--snapshot 3000 random bytes" "snap.h5" -- renx --snapshot "$R/snap.h5"
new_row; head -c 20000 "$bed_h5" >"$R/snap.h5"
row $F "truncated file" "--snapshot the first 20000 bytes of bed_reduced.h5" "snap.h5" -- renx --snapshot "$R/snap.h5"
new_row; cp "$bed_h5" "$R/snap.h5"; "$py" -c "import h5py,sys; del h5py.File(sys.argv[1],'a')['particles/radius']" "$R/snap.h5"
row $F "missing key" "--snapshot a particle snapshot without /particles/radius" "snap.h5|radius" -- renx --snapshot "$R/snap.h5"
new_row; cp "$bed_h5" "$R/snap.h5"
"$py" -c "
import h5py,sys
f=h5py.File(sys.argv[1],'a'); r=f['particles/radius']; r[0]=float('nan')" "$R/snap.h5"
row $F "non-finite value" "--snapshot a particle snapshot with radius[0] = nan" "snap.h5|radius" -- renx --snapshot "$R/snap.h5"
new_row
row $F "missing file" "--snapshot a file that does not exist" "absent.h5" -- renx --snapshot "$R/absent.h5"
new_row; : >"$R/file"
row $F "unwritable output" "--out under a regular file" "--out|file" -- "$ren" --out "$R/file/o" --bursts 2 --frames-per-burst 2 --width 256 --height 400
new_row; : >"$R/o"
row $F "unwritable output" "--out a regular file (a directory is expected)" "--out" -- renx
new_row; mkdir "$R/o"; cp "$bed_h5" "$R/o/snap.h5"
row $F "output equal to an input" "--overwrite --out DIR with the --snapshot inside DIR" "--out|snap.h5" -- \
  renx --overwrite --snapshot "$R/o/snap.h5"
new_row
row $F "saturated output" "--bit-depth 8 with the run1 preset (grey levels up to ~1700): frames clipped at 255" \
  "--bit-depth|saturat" -- renx --bit-depth 8
new_row; cp -r "$fr" "$R/o"
row $F "existing output" "--out a non-empty directory without --overwrite" "--out|overwrite" -- renx

# ---------------------------------------------------------------------------------------------------------
# run-dns: scenes
F=run-dns
dnsx() { x "$dns" "$R/scene.toml" --out "$R/o" "$@"; }
new_row; row $F "missing file" "a scene that does not exist" "absent.toml" -- "$dns" "$R/absent.toml" --out "$R/o"
new_row; : >"$R/scene.toml"; row $F "empty file" "an empty scene" "scene.toml|domain" -- dnsx
new_row; head -c 60 "$tmp/couette.toml" >"$R/scene.toml"
row $F "truncated file" "the first 60 bytes of couette.toml" "scene.toml" -- dnsx
new_row; garbage "$R/scene.toml" 2000; row $F "garbage file" "2000 random bytes as a scene" "scene.toml" -- dnsx
new_row; scene_mut 's/^cells = .*/cells = [4, 32, 4/'
row $F "TOML syntax error" "cells = [4, 32, 4 (unclosed array)" "scene.toml|syntax error at line" -- dnsx
new_row; scene_mut 's/^viscosity_pa_s = .*/viscosity_pa_s = 1e-3 1e-3/'
row $F "TOML syntax error" "viscosity_pa_s = 1e-3 1e-3" "scene.toml|line 11" -- dnsx
new_row; scene_mut '/^spacing_m/d'; row $F "missing key" "no domain.spacing_m" "scene.toml|domain.spacing_m" -- dnsx
new_row; scene_mut '/^end_time_s/d'
row $F "missing key" "neither time.end_time_s nor time.max_steps" "scene.toml|end_time_s" -- dnsx
new_row; scene_mut 's/^\[fluid\]/[fluid]\ntemperature_k = 293/'
row $F "unknown key" "fluid.temperature_k (not a key)" "scene.toml|fluid.temperature_k" -- dnsx
new_row; scene_mut 's/viscosity_pa_s/viscocity_pa_s/'
row $F "misspelled key" "fluid.viscocity_pa_s" "scene.toml|viscocity_pa_s|did you mean 'viscosity_pa_s'" -- dnsx
new_row; scene_mut 's/^\[output\]/[outputs]/'
row $F "misspelled key" "table [outputs]" "scene.toml|outputs|did you mean 'output'" -- dnsx
new_row; scene_mut 's/^cells = .*/cells = "4, 32, 4"/'; row $F "wrong type" "domain.cells = \"4, 32, 4\"" "scene.toml|domain.cells" -- dnsx
new_row; scene_mut 's/^cells = .*/cells = [4, 32]/'; row $F "wrong type" "domain.cells = [4, 32] (2 of 3)" "scene.toml|domain.cells" -- dnsx
new_row; scene_mut 's/^dt_s = .*/dt_s = "0.5"/'; row $F "wrong type" "time.dt_s = \"0.5\"" "scene.toml|time.dt_s" -- dnsx
new_row; scene_mut 's/^end_time_s = .*/max_steps = 1.5/'; row $F "wrong type" "time.max_steps = 1.5" "scene.toml|time.max_steps" -- dnsx
new_row; scene_mut 's/"wall"/"slip"/'; row $F "unknown value" "domain.boundaries with \"slip\"" "scene.toml|domain.boundaries" -- dnsx
new_row; scene_mut 's/^kind = .*/kind = "turbulent"/'; row $F "unknown value" "initial.kind = \"turbulent\"" "scene.toml|initial.kind" -- dnsx
new_row; scene_mut 's/^end_time_s = .*/end_time_s = inf/'; row $F "non-finite value" "time.end_time_s = inf" "scene.toml|time.end_time_s" -- dnsx
new_row; scene_mut 's/^viscosity_pa_s = .*/viscosity_pa_s = nan/'; row $F "non-finite value" "fluid.viscosity_pa_s = nan" "scene.toml|fluid.viscosity_pa_s" -- dnsx
new_row; scene_mut 's/^upper_velocity_m_s = .*/upper_velocity_m_s = [inf, 0.0, 0.0]/'
row $F "non-finite value" "walls.upper_velocity_m_s = [inf, 0, 0]" "scene.toml|walls.upper_velocity_m_s" -- dnsx
new_row; scene_mut 's/^dt_s = .*/dt_s = inf/'; row $F "non-finite value" "time.dt_s = inf" "scene.toml|time.dt_s" -- dnsx
new_row; scene_mut 's/^spacing_m = .*/spacing_m = 1e300/'
row $F "out-of-range value" "domain.spacing_m = 1e300 (L_y^2 overflows)" "scene.toml|domain.spacing_m" -- dnsx
new_row; scene_mut 's/^spacing_m = .*/spacing_m = 0.0/'; row $F "zero value" "domain.spacing_m = 0" "scene.toml|domain.spacing_m" -- dnsx
new_row; scene_mut 's/^cells = .*/cells = [4, 32, -4]/'; row $F "negative value" "domain.cells = [4, 32, -4]" "scene.toml|domain.cells" -- dnsx
new_row; scene_mut 's/^density_kg_m3 = .*/density_kg_m3 = -1000.0/'; row $F "negative value" "fluid.density_kg_m3 = -1000" "scene.toml|fluid.density_kg_m3" -- dnsx
new_row; scene_mut 's/^cells = .*/cells = [1048576, 1048576, 1048576]/'
row $F "out-of-range value" "domain.cells = [1048576, 1048576, 1048576] (1e18 cells)" "scene.toml|domain.cells" -- dnsx
new_row; scene_mut 's/^series_every = .*/series_every = -5/'; row $F "negative value" "output.series_every = -5" "scene.toml|output.series_every" -- dnsx
new_row; scene_mut 's/^diffusion = .*/diffusion = "crank-nicolson"\ncfl = 2.0/'; row $F "out-of-range value" "time.cfl = 2" "scene.toml|time.cfl" -- dnsx
new_row; scene_mut 's/^\[walls\]/[driving]\nbody_force_n_m3 = 0.8\nflow_rate_m2_s = 1e-4\n[walls]/'
row $F "conflicting keys" "driving.body_force_n_m3 and driving.flow_rate_m2_s" "scene.toml|driving" -- dnsx
new_row; scene_mut 's/^diffusion = .*/diffusion = "explicit"/'
row $F "out-of-range value" "explicit diffusion with dt_s = 0.5 (beyond the viscous limit)" "scene.toml|time.dt_s" -- dnsx
new_row; scene_mut ''
row $F "rank count" "mpirun -np 3 on N_z = 4" "scene.toml|domain.cells|not divisible by the 3 MPI ranks" -- "${np3[@]}" "$dns" "$R/scene.toml" --out "$R/o"

# run-dns: restarts
new_row; scene_mut ''; garbage "$R/ck.h5" 4000
row $F "garbage checkpoint" "--restart 4000 random bytes" "ck.h5" -- dnsx --restart "$R/ck.h5"
new_row; scene_mut ''; head -c 3000 "$ck" >"$R/ck.h5"
row $F "truncated checkpoint" "--restart the first 3000 bytes of a checkpoint" "ck.h5" -- dnsx --restart "$R/ck.h5"
new_row; scene_mut 's/^cells = .*/cells = [8, 32, 4]/'
row $F "checkpoint of another grid" "--restart a [4, 32, 4] checkpoint for cells = [8, 32, 4]" "checkpoint.h5|domain.cells" -- dnsx --restart "$ck"
new_row; scene_mut ''
row $F "wrong-schema checkpoint" "--restart a Profile .h5" "boyer_bed_a.h5" -- dnsx --restart "$prof_h5"
new_row; scene_mut ''
row $F "missing file" "--restart a checkpoint that does not exist" "absent.h5" -- dnsx --restart "$R/absent.h5"
new_row; dem_mut ''
row $F "wrong-schema checkpoint" "a particle scene restarted from a fluid checkpoint" "checkpoint.h5" -- dnsx --restart "$ck"

# run-dns: particle scenes
new_row; dem_mut 's/^dt_s = .*/dt_s = 1e-2/'
row $F "out-of-range value" "DEM dt_s = 1e-2 with collision_time_s = 4e-4" "scene.toml|time.dt_s|0.0004" -- dnsx
new_row; dem_mut "s|^initial = .*|initial = \"$prof_h5\"|"
row $F "wrong-schema file" "particles.initial = a Profile .h5" "boyer_bed_a.h5" -- dnsx
new_row; dem_mut ''; garbage "$R/bed_reduced.h5" 3000
row $F "garbage file" "particles.initial: 3000 random bytes" "bed_reduced.h5" -- dnsx
new_row; dem_mut ''; head -c 30000 "$bed_h5" >"$R/bed_reduced.h5"
row $F "truncated file" "particles.initial: the first 30000 bytes of bed_reduced.h5" "bed_reduced.h5" -- dnsx
new_row; dem_mut 's/^initial = .*/initial = "absent.h5"/'
row $F "missing file" "particles.initial = absent.h5" "absent.h5|particles.initial" -- dnsx
new_row; dem_mut 's/^restitution = .*/restitution = 0.0/'; row $F "zero value" "dem.restitution = 0" "scene.toml|dem.restitution" -- dnsx
new_row; dem_mut 's/^friction = .*/friction = -0.15/'; row $F "negative value" "dem.friction = -0.15" "scene.toml|dem.friction" -- dnsx
new_row; dem_mut 's/^normal = .*/normal = "linear"/'; row $F "unknown value" "dem.normal = \"linear\"" "scene.toml|dem.normal" -- dnsx
new_row; dem_mut 's/^\[dem\]/[dem]\ngravity_m_s2 = [0.0, nan, 0.0]/'; row $F "non-finite value" "dem.gravity_m_s2 = [0, nan, 0]" "scene.toml|dem.gravity_m_s2" -- dnsx
new_row; dem_mut 's/^\[dem\]/[bed]\nmobile = 10\n[dem]/'
row $F "conflicting keys" "both [particles] and [bed]" "scene.toml|bed" -- dnsx
new_row; sed -e 's/^mobile = .*/mobile = 100000/' -e 's/^max_time_s = .*/max_time_s = 0.001/' "$src/datasets/scenes/bed_reduced.toml" >"$R/scene.toml"
row $F "out-of-range value" "bed.mobile = 100000 spheres in a 10 x 40 x 5 mm box" "scene.toml|bed.mobile" -- dnsx
new_row; dem_mut 's/^cells = .*/cells = [10, 40, 2]/'
row $F "rank count" "mpirun -np 2 on a 2 mm deep particle box (slabs thinner than a list reach)" "scene.toml|2 ranks" -- \
  "${np2[@]}" "$dns" "$R/scene.toml" --out "$R/o"

# run-dns: outputs
new_row; scene_mut ''; row $F "output equal to an input" "--out equal to the scene file" "--out|scene.toml" -- "$dns" "$R/scene.toml" --out "$R/scene.toml"
new_row; scene_mut ''; : >"$R/file"; row $F "unwritable output" "--out under a regular file" "--out|file" -- "$dns" "$R/scene.toml" --out "$R/file/o"
new_row; scene_mut ''; : >"$R/o"; row $F "unwritable output" "--out a regular file (a directory is expected)" "--out" -- dnsx
new_row; scene_mut ''; row $F "missing option" "no --out" "--out" -- "$dns" "$R/scene.toml"
new_row; scene_mut ''; row $F "unknown option" "--output DIR (not an option)" "--output" -- "$dns" "$R/scene.toml" --output "$R/o"

# ---------------------------------------------------------------------------------------------------------
# dns-profiles (on the one-step resting bed's run, $tmp/ck_rest: snapshots at t = 0 and 2e-5 s)
F=dns-profiles
control "dns-profiles on the resting bed" "$prof" "$tmp/ck_rest" --from 0 --to 1 --out "$tmp/ck_rest_profile.h5"
run_copy() { cp -r "$tmp/ck_rest" "$R/run"; }  # run_copy: a copy of the run in $R/run, to spoil
new_row; : >"$R/file"; row $F "wrong-schema file" "a regular file as the run directory" "file|run-dns output directory" -- "$prof" "$R/file" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; rm "$R/run/scene.toml"; row $F "wrong-schema file" "a run directory without scene.toml" "run|run-dns output directory" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; row $F "option out of range" "--from 5 --to 6 (no snapshot in the window)" "--from/--to|span" -- "$prof" "$R/run" --from 5 --to 6 --out "$R/p.h5"
new_row; run_copy; row $F "option out of range" "--from 1 --to 0" "--from/--to" -- "$prof" "$R/run" --from 1 --to 0 --out "$R/p.h5"
new_row; run_copy; row $F "non-finite option" "--to nan" "--from/--to" -- "$prof" "$R/run" --from 0 --to nan --out "$R/p.h5"
new_row; run_copy; row $F "option out of range" "--blocks 0" "--blocks" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --blocks 0
new_row; run_copy; row $F "option out of range" "--blocks 9 (more than the window's snapshots)" "--blocks" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --blocks 9
new_row; run_copy; row $F "option out of range" "--dy-d-p 0" "--dy-d-p" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --dy-d-p 0
new_row; run_copy; row $F "option out of range" "--kernel-width-d-p 100 (wider than half the channel)" "--kernel-width-d-p" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --kernel-width-d-p 100
new_row; run_copy; row $F "option out of range" "--interface-phi 1.5" "--interface-phi" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --interface-phi 1.5
new_row; run_copy; row $F "option out of range" "--static-strain -1" "--static-strain" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --static-strain -1
new_row; run_copy; row $F "option out of range" "--rate fluids (not fluid or particles)" "--rate" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5" --rate fluids
new_row; run_copy; echo "[paper_run" >"$R/run/scene.toml"; row $F "garbage file" "a scene.toml that is not TOML" "scene.toml" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; printf '\n[paper_run]\nreference_height_m = -1.0\n' >>"$R/run/scene.toml"; row $F "option out of range" "a scene with paper_run.reference_height_m = -1" "scene.toml|reference_height_m" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; snap=$(ls "$R/run/snapshots"/snap_*.h5 | tail -1)
"$py" -c "import h5py; h5py.File('$snap', 'r+').attrs['schema_version'] = 99"
row $F "wrong-schema file" "a snapshot with schema_version = 99" "$(basename "$snap")|schema_version" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; snap=$(ls "$R/run/snapshots"/snap_*.h5 | tail -1); garbage "$snap"
row $F "garbage file" "3000 random bytes as the last snapshot" "$(basename "$snap")" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; snap=$(ls "$R/run/snapshots"/snap_*.h5 | tail -1)
"$py" -c "import h5py; del h5py.File('$snap', 'r+')['particles/radius']"
row $F "missing key" "a snapshot without /particles/radius" "$(basename "$snap")|radius" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/p.h5"
new_row; run_copy; snap=$(ls "$R/run/snapshots"/snap_*.h5 | tail -1)
row $F "output equal to an input" "--out equal to a snapshot of the window" "--out|$(basename "$snap")" -- "$prof" "$R/run" --from 0 --to 1 --out "$snap"
new_row; run_copy; row $F "missing option" "no --out" "--out" -- "$prof" "$R/run" --from 0 --to 1
new_row; run_copy; row $F "missing option" "no --from/--to" "--from/--to" -- "$prof" "$R/run" --out "$R/p.h5"
new_row; run_copy; : >"$R/file"; row $F "unwritable output" "--out under a regular file" "--out|file" -- "$prof" "$R/run" --from 0 --to 1 --out "$R/file/p.h5"

# ---------------------------------------------------------------------------------------------------------
# rheology-correlations, make-rheology-datasets
F=rheology-correlations
new_row; row $F "option out of range" "--points 2" "--points" -- "$cor" --out "$R/o" --points 2
new_row; row $F "wrong type" "--points 1e300" "--points" -- "$cor" --out "$R/o" --points 1e300
new_row; row $F "missing option" "no --out" "--out" -- "$cor"
new_row; : >"$R/file"; row $F "unwritable output" "--out under a regular file" "--out|file" -- "$cor" --out "$R/file/o"
new_row; : >"$R/o"; row $F "unwritable output" "--out a regular file (a directory is expected)" "--out" -- "$cor" --out "$R/o"
F=make-rheology-datasets
new_row; row $F "wrong type" "--seed -1" "--seed" -- "$mkd" --out "$R/o" --seed -1
new_row; row $F "missing option" "no --out" "--out" -- "$mkd"
new_row; : >"$R/file"; row $F "unwritable output" "--out under a regular file" "--out|file" -- "$mkd" --out "$R/file/o"
new_row; : >"$R/o"; row $F "unwritable output" "--out a regular file (a directory is expected)" "--out" -- "$mkd" --out "$R/o"

# ---------------------------------------------------------------------------------------------------------
# The table.
{
  echo "# The bad-input matrix"
  echo
  echo "Written by \`tests/bad_inputs/bad_inputs_test.sh\` (ctest \`bad_input_matrix\`; regenerate with"
  echo "\`BAD_INPUTS_DOC=docs/bad-inputs.md bash tests/bad_inputs/bad_inputs_test.sh build/release . mpirun\`)."
  echo "Every row must exit 2 with one line on stderr, \"PROGRAM: ...\", naming the file and the field, key or"
  echo "option at fault (\"must name\": the substrings the line must contain), and must leave no partial output"
  echo "(its outputs absent, or a previous output unchanged). The last column is \`ok\` or the assertions that"
  echo "fail. \$TMP is the test's scratch directory (its rNN: the row's inputs and outputs), \$SRC the source"
  echo "tree. $n rows; $(grep -c '| ok |$' "$rows_md") pass all three assertions."
  echo
  echo "| # | program | input class | given | must name | exit | message (stderr) | result |"
  echo "|---|---|---|---|---|---|---|---|"
  cat "$rows_md"
} >"$tmp/bad-inputs.md"
[ -n "${BAD_INPUTS_DOC:-}" ] && cp "$tmp/bad-inputs.md" "$BAD_INPUTS_DOC"
echo "$n rows, $(grep -c '| ok |$' "$rows_md") pass; $((SECONDS - started)) s"
finish
