name: jump
