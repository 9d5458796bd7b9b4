# Sourced by .ci/run and .ci/sanitizers: `stage NAME` prints a header; each stage's wall time is printed when
# the next one starts, and `stage done` prints all of them. A failure names the stage it happened in.
stage_name="" stage_start=$SECONDS summary=""
stage() {
  if [[ -n $stage_name ]]; then
    local took=$((SECONDS - stage_start))
    printf '===== %s took %d min %02d s =====\n' "$stage_name" $((took / 60)) $((took % 60))
    summary+=$(printf '%4d min %02d s  %s' $((took / 60)) $((took % 60)) "$stage_name")$'\n'
  fi
  stage_name=$1 stage_start=$SECONDS
  if [[ $stage_name == done ]]; then
    printf '\n===== stage times (wall, %d s in all) =====\n%s' "$SECONDS" "$summary"
  else
    printf '\n===== %s UTC: %s =====\n' "$(date -u +%H:%M:%S)" "$stage_name"
  fi
}
trap 'rc=$?; ((rc == 0)) || printf "\n===== FAILED (exit %d) in stage: %s =====\n%s" $rc "$stage_name" "$summary"' EXIT
