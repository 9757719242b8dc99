name: run
