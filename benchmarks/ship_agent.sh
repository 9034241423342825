#!/usr/bin/env bash
# Kept for old commands in the docs: `epistrap ship RUN_DIR NAME [--checkpoint CKPT]` does this now.
exec epistrap ship "$1" "$2" ${3:+--checkpoint "$3"}
