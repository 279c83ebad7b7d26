from swarmnav.cli import main

main()
