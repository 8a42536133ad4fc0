from aofstsm.cli import main

main()
