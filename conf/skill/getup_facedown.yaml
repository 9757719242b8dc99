name: getup_facedown
