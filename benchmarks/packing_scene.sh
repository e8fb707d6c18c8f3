# shellcheck shell=bash
# Shared by the benchmark scripts (sourced, not run): the scene of a packing file in its own box.
#
# packing_scene TITLE PACKING MODE SCENE
#   writes SCENE: the disks of PACKING (tools/make_packing.sh format: the first line names the
#   box) in a box of four walls at the packing's bounds, local damping 0.7, one step, no output
#   but the summary; MODE "bonded" bonds every touching pair (R_t = 20 kN, so that none breaks),
#   any other MODE forms no bonds. TITLE goes into the scene's first comment line.
packing_scene() {
  local title=$1 packing=$2 mode=$3 scene=$4 x0 y0 x1 y1
  read -r _ _ x0 y0 x1 y1 < <(head -1 "$packing")
  {
    echo "# $title"
    echo "[packing]"
    echo "file = \"$packing\""
    echo "[box]"
    echo "xmin = $x0"
    echo "ymin = $y0"
    echo "xmax = $x1"
    echo "ymax = $y1"
    if [[ $mode == bonded ]]; then
      echo "[bond]"
      echo "all_contacts = true"
      echo "Rt = 20e3"
    fi
    echo "[damping]"
    echo "local = 0.7"
    echo "[run]"
    echo "steps = 1"
    echo "[output]"
    echo "every = 1000000000"
  } >"$scene"
}

# sheared_packing_scene TITLE PACKING SCENE RATE STRAIN
#   writes SCENE: packing_scene's bonded packing with dt_factor 0.25 and one biaxial stage
#   (confining 100 kPa, strain rate RATE 1/s, to axial strain STRAIN).
sheared_packing_scene() {
  local title=$1 packing=$2 scene=$3 rate=$4 strain=$5
  packing_scene "$title" "$packing" bonded "$scene"
  # A scene with stages has no [run] length: the stage sets it.
  sed -i -e '/^steps = 1$/d' -e 's/^\[run\]$/[run]\ndt_factor = 0.25/' "$scene"
  cat >>"$scene" <<SCENE
[[stages]]
kind = "biaxial"
confining = 100000
strain_rate = $rate
axial_strain = $strain
SCENE
}
