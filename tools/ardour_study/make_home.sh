#!/bin/bash
# make_home.sh NAME PLUGIN_DIR: a $HOME (/tmp/ardour-study/home-NAME) whose ~/.vst3 and ~/.lv2 hold PLUGIN_DIR's bundles, scanned
h=/tmp/ardour-study/home-$1; mkdir -p $h/.vst3 $h/.lv2
ln -sfn $2/singingbowl.vst3 $h/.vst3/singingbowl.vst3; ln -sfn $2/singingbowl.lv2 $h/.lv2/singingbowl.lv2
HOME=$h LD_LIBRARY_PATH=/usr/lib/ardour7 timeout 120 /usr/lib/ardour7/ardour-vst3-scanner -f $h/.vst3/singingbowl.vst3 2>&1 | grep -v SBTRACE
