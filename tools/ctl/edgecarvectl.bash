# bash completion for edgecarvectl(1); installed as
# /usr/share/bash-completion/completions/edgecarvectl.
_edgecarvectl() {
  local cur prev words cword
  _init_completion || return

  local commands="status stats mesh changes snapshot watch export help"
  local global="--socket --json -x --help"
  case $prev in
    --socket)
      _filedir sock
      compopt -o filenames
      COMPREPLY+=($(compgen -W "/run/edgecarve.sock" -- "$cur"))
      return ;;
    -o)
      _filedir ply
      COMPREPLY+=($(compgen -W "-" -- "$cur"))
      return ;;
    --state-dir)
      _filedir -d
      return ;;
    -x | -n | --center | --radius | --map | --run | --since)
      return ;;
  esac

  # The command is the first word that is neither an option nor its value.
  local i command=""
  for ((i = 1; i < cword; i++)); do
    case ${words[i]} in
      --socket | -o | -x | -n | --center | --radius | --state-dir | --map | --run | --since) ((i++)) ;;
      -*) ;;
      *) command=${words[i]}; break ;;
    esac
  done

  case $command in
    "") COMPREPLY=($(compgen -W "$commands $global" -- "$cur")) ;;
    help) COMPREPLY=($(compgen -W "${commands% help}" -- "$cur")) ;;
    mesh) COMPREPLY=($(compgen -W "-o --center --radius $global" -- "$cur")) ;;
    changes) COMPREPLY=($(compgen -W "--since $global" -- "$cur")) ;;
    watch) COMPREPLY=($(compgen -W "-n $global" -- "$cur")) ;;
    export) COMPREPLY=($(compgen -W "-o --state-dir --map --run --help" -- "$cur")) ;;
    *) COMPREPLY=($(compgen -W "$global" -- "$cur")) ;;
  esac
}
complete -F _edgecarvectl edgecarvectl
