name: glide
