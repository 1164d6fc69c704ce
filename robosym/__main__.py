from robosym.cli import main

main()
