name: roll
