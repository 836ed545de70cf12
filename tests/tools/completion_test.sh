#!/bin/bash
# `teleop completion bash` sourced in bash: the completion function answers as bash asks it
# (COMP_WORDS, COMP_CWORD) with the subcommands and options of the command line itself.
# Usage: completion_test.sh path/to/teleop
set -u
teleop="$1"
script="$("$teleop" completion bash)" || { echo "FAIL: teleop completion bash exited $?"; exit 1; }
eval "$script"
failures=0
# complete WORDS...: COMPREPLY for the last word (may be empty).
complete_words() {
  COMP_WORDS=("$@")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  COMPREPLY=()
  _teleop_complete
  printf '%s\n' "${COMPREPLY[@]}"
}
expect_has() {  # expect_has WANTED WORDS...
  local wanted="$1"; shift
  if ! complete_words "$@" | grep -qx -- "$wanted"; then
    echo "FAIL: '$*' does not offer '$wanted' (offered: $(complete_words "$@" | tr '\n' ' '))"
    failures=$((failures + 1))
  fi
}
expect_lacks() {
  local unwanted="$1"; shift
  if complete_words "$@" | grep -qx -- "$unwanted"; then
    echo "FAIL: '$*' offers '$unwanted'"
    failures=$((failures + 1))
  fi
}
expect_empty() {
  if [[ -n "$(complete_words "$@")" ]]; then
    echo "FAIL: '$*' offers words, expected none (file names by -o default)"
    failures=$((failures + 1))
  fi
}
expect_has sim teleop ""
expect_has doctor teleop d
expect_has completion teleop c
expect_lacks step teleop ""            # A subcommand of sim, not of teleop.
expect_has step teleop sim st
expect_lacks sim teleop sim ""
expect_has --duration teleop sim step --d
expect_has --help teleop sim step --
expect_has --config teleop doctor --c
expect_lacks --participants teleop sim step --   # Options of another command.
expect_empty teleop doctor --config ""           # A value: files, from bash.
expect_has bash teleop completion ""
complete -p teleop | grep -q -- "-F _teleop_complete" || {
  echo "FAIL: complete -p teleop: $(complete -p teleop)"; failures=$((failures + 1)); }
if ((failures > 0)); then
  echo "$failures failed"
  exit 1
fi
echo "completion: all cases passed"
