#!/bin/bash
# make_session.sh HOME NAME PTYPE NTRACKS [MIDS] [SECONDS]: session /tmp/ardour-study/sessions/NAME (MIDS default midi/A.mid,midi/B.mid; 4 s)
cd /tmp/ardour-study; export HOME=$1; name=$2
uri=urn:singingbowl:instrument; [ "$3" = VST3 ] && uri=2046504473616C633177625300000000
rm -rf sessions/$name
SB_SESSION_DIR=/tmp/ardour-study/sessions/$name SB_SESSION_NAME=$name SB_NTRACKS=$4 SB_PTYPE=$3 SB_URI=$uri \
  timeout 300 ardour7-lua /work/shared/tools/ardour/create_session.lua > sessions/create_$name.log 2>&1 || { echo create failed; tail sessions/create_$name.log; exit 1; }
python3 /work/shared/tools/ardour/inject_midi.py sessions/$name $name ${5:-midi/A.mid,midi/B.mid} ${6:-4} > /dev/null
grep "plugin 0" sessions/create_$name.log; ls -la sessions/$name/$name.ardour | awk '{print $5, $9}'
