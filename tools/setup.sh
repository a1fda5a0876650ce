#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian 12 machine: Debian's ROS 1 packages, the venv, the catkin workspace.
# Every step checks first and does nothing when it is already done, so a second run takes seconds.
# Concurrent runs wait for each other (a flock on .setup.lock) and apt waits for the dpkg lock, so two
# `make` targets started at once, or an apt run elsewhere on the machine, do not make the set-up fail.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv
WS=$ROOT/.catkin_ws
LOCK=$ROOT/.setup.lock     # ignored (.gitignore); outside .catkin_ws so that `make clean` cannot remove it mid-run
LOCK_WAIT_S=1800           # a first set-up (apt, torch, catkin_make) takes minutes; a hung one should not block forever
DPKG_LOCK_WAIT_S=600

# 0. One set-up at a time: a second run waits here, then finds every step done. fd 9 holds the lock until exit.
exec 9>"$LOCK"
if ! flock -n 9; then
  echo "[setup] another set-up is running; waiting for it (lock $LOCK)"
  flock -w "$LOCK_WAIT_S" 9 \
    || { echo "[setup] gave up after ${LOCK_WAIT_S} s waiting for $LOCK (held by: $(fuser "$LOCK" 2>/dev/null || echo '?'))" >&2; exit 1; }
fi

APT_PACKAGES=(
  ros-core catkin ros-message-generation python3-genpy python3-nose
  rosbash   # rosrun, roscd: what the docs show (rosrun tf_node spawn_model ...)
  python3-rospy python3-roslaunch python3-rostopic python3-rostest python3-rosbag python3-rosservice
  python3-tf2-ros python3-tf2-msgs ros-tf2-msgs python3-tf2-geometry-msgs
  # robot_world.launch: the real robot_state_publisher, from robot_description and joint_states
  ros-robot-state-publisher
  # the JointTrajectoryControllerState message embeds trajectory_msgs: catkin needs its cmake config
  libtrajectory-msgs-dev
  ros-std-msgs ros-std-srvs ros-sensor-msgs ros-geometry-msgs ros-nav-msgs ros-trajectory-msgs ros-rosgraph-msgs
  python3-std-msgs python3-std-srvs python3-sensor-msgs python3-geometry-msgs python3-nav-msgs
  python3-trajectory-msgs python3-rosgraph-msgs python3-cv-bridge librostest-dev
  python3-venv python3-dev
  # the web page's browser test (Selenium drives Debian's chromium through chromium-driver) and the rviz
  # views with their screenshot under Xvfb (software GL from Mesa)
  chromium chromium-driver rviz xvfb libgl1-mesa-dri python3-visualization-msgs ros-visualization-msgs
  # ip netns: the namespace hosts of the distributed tests and make distributed
  iproute2
)
# The page's editor and plots are bundled from npm (step 4); Debian's npm only where no npm is installed.
command -v npm >/dev/null 2>&1 || APT_PACKAGES+=(npm)

# 1. Debian packages: install only what dpkg does not report as installed.
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] apt: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  # Wait for another apt/dpkg (unattended-upgrades, a colleague's install) instead of failing on its lock.
  # 9>&-: a daemon a package might start must not inherit and keep the set-up lock.
  APT=($SUDO apt-get -o DPkg::Lock::Timeout="$DPKG_LOCK_WAIT_S")
  "${APT[@]}" update -qq 9>&-
  DEBIAN_FRONTEND=noninteractive "${APT[@]}" install -y -qq --no-install-recommends "${missing[@]}" >/dev/null 9>&-
fi

# 2. The web page's JS: CodeMirror 6 and uPlot at the versions of package-lock.json (npm ci), CodeMirror
#    bundled by esbuild into one ES module, all into src/tf_node/web/static/vendor/ (ignored): the page
#    loads nothing from a CDN. Redone only when the lock file or the entry module changes.
FRONT=$ROOT/src/tf_node/web/frontend
VENDOR=$ROOT/src/tf_node/web/static/vendor
FRONT_HASH=$(cat "$FRONT/package-lock.json" "$FRONT/editor.mjs" | sha256sum | cut -d' ' -f1)
#    It needs nothing of steps 3 and 4, so it runs beside them (a fresh clone's set-up waits on pip and
#    catkin_make, not on the CPU) and is waited for at the end.
WEB_PID=
if [ "$(cat "$VENDOR/.bundle.sha256" 2>/dev/null)" != "$FRONT_HASH" ]; then
  echo "[setup] web: npm ci and bundling the page's editor and plots (beside the venv and catkin_make)"
  ( cd "$FRONT" && npm ci --no-audit --no-fund --loglevel=error >/dev/null 9>&- \
      && mkdir -p "$VENDOR" \
      && node_modules/.bin/esbuild editor.mjs --bundle --format=esm --minify --log-level=warning \
           --outfile="$VENDOR/editor.js" \
      && cp node_modules/uplot/dist/uPlot.iife.min.js node_modules/uplot/dist/uPlot.min.css "$VENDOR/" \
      && echo "$FRONT_HASH" > "$VENDOR/.bundle.sha256" ) 9>&- &
  WEB_PID=$!
fi

# 3. The venv, from Debian's interpreter so that rospy and friends are visible.
if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] venv: creating $VENV"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
REQ_HASH=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat "$VENV/.requirements.sha256" 2>/dev/null)" != "$REQ_HASH" ]; then
  echo "[setup] venv: installing requirements.txt"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r requirements.txt 2>&1 | grep -v "is ignored: it is neither" || true
  "$VENV/bin/python" -c "import torch, pybullet, cv2, yaml, rospy, tf2_ros" \
    || { echo "[setup] venv: imports failed after install" >&2; exit 1; }
  echo "$REQ_HASH" > "$VENV/.requirements.sha256"
fi

# 4. The catkin workspace, with this repo's entries linked into its src/tf_node/. catkin_make is incremental;
#    it runs only when a build input is newer than the last build.
mkdir -p "$WS/src"
# The package in the workspace is a folder of links to the repo's entries, not one link to the repo: the repo
# holds this workspace, and rosrun's `find -L` through a link to the repo met the workspace again, so every
# executable was found several times ("non-unique executable"). A workspace of the old kind is replaced.
PKG_LINKS=$WS/src/tf_node
if [ -L "$PKG_LINKS" ]; then rm "$PKG_LINKS"; rm -f "$WS/.built"; fi
mkdir -p "$PKG_LINKS"
for entry in "$ROOT"/* "$ROOT/data"; do   # data/ may not exist yet: launch files name $(find tf_node)/data/...
  name=$(basename "$entry")
  [ -L "$PKG_LINKS/$name" ] || ln -sfn "$entry" "$PKG_LINKS/$name"
done
for link in "$PKG_LINKS"/*; do   # an entry the repo no longer has
  [ -L "$link" ] && [ "$(basename "$link")" != data ] && [ ! -e "$link" ] && rm "$link"
done
STAMP=$WS/.built
if [ ! -f "$STAMP" ] || [ -n "$(find package.xml CMakeLists.txt setup.py msg srv scripts -newer "$STAMP" 2>/dev/null | head -1)" ]; then
  echo "[setup] catkin_make in $WS"
  # catkin_make must see the venv's python (catkin_pkg comes from Debian through system-site-packages).
  ( export PATH="$VENV/bin:$PATH"; cd "$WS" && catkin_make -DPYTHON_EXECUTABLE="$VENV/bin/python" >"$WS/build.log" 2>&1 ) \
    || { tail -40 "$WS/build.log" >&2; echo "[setup] catkin_make failed (log: $WS/build.log)" >&2; exit 1; }
  touch "$STAMP"
fi
if [ -n "$WEB_PID" ]; then
  wait "$WEB_PID" || { echo "[setup] web: bundling failed" >&2; exit 1; }
fi
echo "[setup] ready: source tools/env.sh"
