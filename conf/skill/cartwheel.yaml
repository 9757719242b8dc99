name: cartwheel
