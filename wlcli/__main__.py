from wlcli.cli import main

main()
