name: punch
