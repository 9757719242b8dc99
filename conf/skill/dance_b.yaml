name: dance_b
