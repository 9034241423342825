#!/usr/bin/env bash
# The cross-family experiment is the study conf/study/families.yaml now (every shipped seed of
# every family on the paper grid, adaptive's DIS and no-DIS halves, one analysis); stage names
# given after OUT are ignored: a rerun skips every complete job.
exec epistrap study families --dir "${1:?OUT}"
