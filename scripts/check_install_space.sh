#!/usr/bin/env bash
# The install space on its own: installs a built tree into a fresh folder (DESTDIR staging of the
# build's CMAKE_INSTALL_PREFIX: catkin writes setup.bash & co. to that absolute prefix, which
# `cmake --install --prefix` does not move, and its setup files are relocatable), then, in an
# environment where only that prefix's setup.bash is sourced (the source tree and the build
# folder are on no path):
#   1. rospack finds the package there, every node type the launch files start and every nodelet
#      library of nodelet_plugins.xml is installed, the distributed launch's env loader takes the
#      prefix's setup.bash;
#   2. fiv_batch finds config/ through the package path (2 frames of the installed walker.bag);
#   3. a downstream CMake package builds and runs against the exported headers and libraries
#      (test/install/consumer);
#   4. for each alternative in INPUTS, its rostest (test/pipeline/pipeline_swap_*.test, the
#      checker from a throwaway package beside the install) runs pipeline.launch from the prefix:
#      every input frame gives a composite frame and a video frame, meshes are closed;
#   5. every other alternative is not run (its minutes), but its launch resolves from the prefix
#      (roslaunch --dump-params: every include, YAML and argument found there).
# The alternatives: the three input:= values (stereo, pointcloud, multicam) and the stereo input's
# swaps of pipeline.launch (sgbm: stereo:=sgbm, mog2: segmentation:=mog2, flow: flow:=farneback,
# honey / smoke: fluid:=...).
# usage: scripts/check_install_space.sh BUILD_DIR [STAGE_DIR] [INPUTS]
#   STAGE_DIR: default a temporary folder (removed at exit); it must lie outside the source tree
#   (roslaunch would find the installed launch files next to the source's). INPUTS: default all
#   eight alternatives (the test bags come from BUILD_DIR/test_data/swaps: `make tests` makes
#   them; multicam needs ../shared/data/multicam_room).
# Exit status 0 when every check passes; the last line says how many passed.
set -uo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 BUILD_DIR [PREFIX] [INPUTS]" >&2
  exit 2
fi
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(realpath "$1")
WORK=$(mktemp -d /tmp/fiv_install_check.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
STAGE=$(realpath -m "${2:-$WORK/stage}")
ALTERNATIVES="stereo pointcloud multicam sgbm mog2 flow honey smoke"
INPUTS=${3:-$ALTERNATIVES}
SWAPS=$BUILD/test_data/swaps
case "$STAGE/" in "$SRC"/*) echo "check_install_space: $STAGE lies inside the source tree $SRC" >&2; exit 2 ;; esac
INSTALL_PREFIX=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$BUILD/CMakeCache.txt")
PREFIX=$STAGE$INSTALL_PREFIX
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
passed=0
fail() { echo "check_install_space: FAIL: $*" >&2; echo "check_install_space: $passed checks passed, then a failure"; exit 1; }
ok() { passed=$((passed + 1)); echo "check_install_space: ok: $*"; }

rm -rf "$STAGE"
DESTDIR=$STAGE cmake --install "$BUILD" > "$WORK/install.log" 2>&1 || { tail -20 "$WORK/install.log"; fail "cmake --install"; }
outside=$(grep -E "^-- (Installing|Up-to-date): " "$WORK/install.log" | grep -v -- " $STAGE/" | head -3)
[ -z "$outside" ] || fail "files installed outside $STAGE: $outside"
ok "DESTDIR=$STAGE cmake --install $BUILD: prefix $PREFIX ($(grep -cE '^-- Installing' "$WORK/install.log") files)"

# Runs a command with only the prefix sourced: no ROS_PACKAGE_PATH, CMAKE_PREFIX_PATH,
# LD_LIBRARY_PATH or PYTHONPATH from this shell, and not from inside the source tree.
in_prefix() {
  env -i HOME="$HOME" PATH=/usr/bin:/bin:/usr/sbin:/sbin LANG=C.UTF-8 TMPDIR=/tmp \
    ROS_MASTER_URI="${ROS_MASTER_URI_OVERRIDE:-http://localhost:11311}" ROS_HOME="$WORK/ros_home" \
    ROS_PACKAGE_PATH_EXTRA="${ROS_PACKAGE_PATH_EXTRA:-}" \
    bash -c 'cd /tmp && set +u && source "$0/setup.bash" && set -u &&
             if [ -n "$ROS_PACKAGE_PATH_EXTRA" ]; then export ROS_PACKAGE_PATH=$ROS_PACKAGE_PATH_EXTRA:$ROS_PACKAGE_PATH; fi &&
             eval "$1"' "$PREFIX" "$1"
}

# 1. What the launch files need.
found=$(in_prefix 'rospack find fluid_in_video') || fail "rospack find fluid_in_video"
[ "$found" = "$PREFIX/share/fluid_in_video" ] || fail "rospack finds fluid_in_video at $found, not in $PREFIX"
case "$(in_prefix 'echo $ROS_PACKAGE_PATH:$CMAKE_PREFIX_PATH:$LD_LIBRARY_PATH:$PYTHONPATH')" in
  *"$SRC"*|*"$BUILD/devel"*) fail "the prefix's environment points into the source tree or the devel space" ;;
esac
ok "rospack find fluid_in_video = $found, nothing of the source tree or devel space on the paths"
missing=""
for t in $(grep -ho 'pkg="fluid_in_video" type="[^"]*"' "$PREFIX"/share/fluid_in_video/launch/*.launch |
           sed 's/.*type="\([^"]*\)"/\1/' | sort -u); do
  [ -x "$PREFIX/lib/fluid_in_video/$t" ] || missing="$missing $t"
done
for l in $(grep -o 'path="lib/[^"]*"' "$PREFIX/share/fluid_in_video/nodelet_plugins.xml" | sed 's/path="lib\/\(.*\)"/\1/'); do
  [ -f "$PREFIX/lib/$l.so" ] || missing="$missing lib/$l.so"
done
[ -z "$missing" ] || fail "not installed:$missing"
ok "every node type of the launch files and every nodelet library is installed"
loader=$PREFIX/share/fluid_in_video/scripts/fiv_env_loader.sh
out=$(env -i HOME="$WORK" PATH=/usr/bin:/bin bash "$loader" 2>&1) || fail "env loader: $out"
setup=$(echo "$out" | sed -n 's/^fiv_env_loader: [^:]*: \(.*setup.bash\), .*/\1/p')
[ -n "$setup" ] && [ "$(realpath "$setup")" = "$PREFIX/setup.bash" ] || fail "the env loader did not take $PREFIX/setup.bash: $out"
ok "pipeline_distributed.launch's env loader takes $PREFIX/setup.bash"

# 2. fiv_batch: config/ through the package path.
in_prefix "rosrun fluid_in_video fiv_batch --bag $PREFIX/share/fluid_in_video/bags/walker.bag --out $WORK/batch --frames 2" \
  > "$WORK/batch.log" 2>&1 || { tail -5 "$WORK/batch.log"; fail "fiv_batch from the prefix"; }
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$WORK/batch/composite.mp4")
[ "$frames" = 2 ] || fail "fiv_batch wrote $frames frames, expected 2"
ok "fiv_batch from the prefix (config through the package path): 2 of 2 frames"

# 3. A downstream package against the exported headers and libraries.
in_prefix "cmake -S $SRC/test/install/consumer -B $WORK/consumer -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 &&
           make -C $WORK/consumer && $WORK/consumer/fiv_install_consumer" > "$WORK/consumer.log" 2>&1 ||
  { tail -20 "$WORK/consumer.log"; fail "downstream package against the prefix"; }
ok "downstream package: $(tail -n 1 "$WORK/consumer.log")"

# 4. The pipeline rostests from the prefix. Their checker scripts live in the source tree's
# test/pipeline; a throwaway package on ROS_PACKAGE_PATH carries copies of them, nothing else.
CHECK=$WORK/pkgs/fluid_in_video_install_check
mkdir -p "$CHECK"
cat > "$CHECK/package.xml" <<'XML'
<?xml version="1.0"?>
<package format="2"><name>fluid_in_video_install_check</name><version>0.0.0</version>
<description>checkers of scripts/check_install_space.sh</description>
<maintainer email="dev@fluid-in-video.invalid">fluid_in_video developers</maintainer><license>GPL-3.0-or-later</license>
</package>
XML
cp "$SRC"/test/pipeline/*.py "$SRC"/test/pipeline/*.yaml "$CHECK/"
declare -A TEST_OF=([stereo]=pipeline_swap_scene [pointcloud]=pipeline_swap_pointcloud [multicam]=pipeline_swap_multicam
                   [sgbm]=pipeline_swap_sgbm [mog2]=pipeline_swap_mog2 [flow]=pipeline_swap_flow
                   [honey]=pipeline_swap_honey [smoke]=pipeline_swap_smoke)
declare -A BAG_OF=([pointcloud]=walker_small_points.bag [multicam]=multicam_small.bag)
for input in $ALTERNATIVES; do
  sed -e 's/pkg="fluid_in_video" type="check_/pkg="fluid_in_video_install_check" type="check_/' \
      -e 's|\$(find fluid_in_video)/test/pipeline/|$(find fluid_in_video_install_check)/|g' \
      "$SRC/test/pipeline/${TEST_OF[$input]}.test" > "$CHECK/${TEST_OF[$input]}.test"
done
for input in $INPUTS; do
  t=${TEST_OF[$input]:-}
  [ -n "$t" ] || fail "unknown alternative '$input' ($ALTERNATIVES)"
  bag=$SWAPS/${BAG_OF[$input]:-walker_small.bag}
  [ -f "$bag" ] || fail "no test bag $bag (make -C $BUILD tests; multicam needs ../shared/data/multicam_room)"
  SECONDS=0
  ROS_PACKAGE_PATH_EXTRA=$WORK/pkgs in_prefix "rostest --text fluid_in_video_install_check $t.test bag:=$bag \
      output_dir:=$WORK/out_$input" > "$WORK/rostest_$input.log" 2>&1
  rc=$?
  grep -q "RESULT: SUCCESS" "$WORK/rostest_$input.log" && [ $rc = 0 ] ||
    { grep -E "FAIL|ERROR|AssertionError|RESULT" "$WORK/rostest_$input.log" | tail -20; fail "rostest $t (input:=$input) from the prefix"; }
  frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 \
           "$WORK/out_$input/composite.mp4" 2>/dev/null)
  ok "rostest $t ($input) from the prefix: SUCCESS, composite.mp4 $frames frames, ${SECONDS} s"
done

# 5. The alternatives not run: their launch resolves from the prefix.
for input in $ALTERNATIVES; do
  case " $INPUTS " in *" $input "*) continue ;; esac
  t=${TEST_OF[$input]}
  ROS_PACKAGE_PATH_EXTRA=$WORK/pkgs in_prefix "roslaunch --dump-params fluid_in_video_install_check $t.test \
      bag:=$SWAPS/${BAG_OF[$input]:-walker_small.bag} output_dir:=$WORK/out_$input" > "$WORK/dump_$input.log" 2>&1 ||
    { tail -5 "$WORK/dump_$input.log"; fail "roslaunch --dump-params $t ($input) from the prefix"; }
  grep -q "/fiv_player/" "$WORK/dump_$input.log" || fail "$t ($input): no player parameters in the dump"
  ok "$input: not run here (its rostest runs from the devel space), its launch resolves from the prefix ($t)"
done
echo "check_install_space: all $passed checks passed (prefix $PREFIX)"
