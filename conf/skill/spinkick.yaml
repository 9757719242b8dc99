name: spinkick
