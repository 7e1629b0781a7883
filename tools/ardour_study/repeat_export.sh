#!/bin/bash
# repeat_export.sh SESSION_DIR NAME N [TAG]: export the session N times, classify each (which instance is silent)
export HOME=${SB_HOME:-/tmp/ardour-study/home}
d=$1; name=$2; n=$3; tag=${4:-$name}
. /work/main/.venv/bin/activate
mkdir -p /tmp/ardour-study/out
for i in $(seq 1 $n); do
  o=/tmp/ardour-study/out/${tag}_$i.wav
  LD_PRELOAD=${SB_PRELOAD:-} timeout 120 ardour7-export -b float -o $o $d $name > /tmp/ardour-study/out/${tag}_$i.log 2>&1
  python /tmp/ardour-study/classify.py $o | sed 's/.*: //'
done
