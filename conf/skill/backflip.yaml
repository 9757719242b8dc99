name: backflip
