name: dance_a
