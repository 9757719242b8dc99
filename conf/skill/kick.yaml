name: kick
