name: crawl
