name: getup_faceup
