#!/usr/bin/env bash
# Training seeds of a recipe, selected and swept, are a study now: conf/study/seeds.yaml (edit
# its recipe or copy it); resumable, `epistrap study seeds status` shows where it stands.
exec epistrap study seeds --dir "${1:-outputs/study/seeds}"
